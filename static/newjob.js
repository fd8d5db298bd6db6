// New simulation: a form built from the preset catalog (GET /api/v1/presets). The request it
// sends is a SimulateRequest; the API's validation errors are shown next to the field their
// JSON pointer names.

import { h, replace, words } from './dom.js';
import { get, execute, ApiError } from './api.js';

/**
 * The form's fields: id, the JSON pointer into the request it stands for, its label and hint.
 * An error whose pointer starts with a field's pointer is shown at that field (the longest
 * match wins); any other error is listed above the form.
 */
const FIELDS = [
  { id: 'robot', pointer: '/scenario/robot', label: 'Robot' },
  { id: 'mass_kg', pointer: '/scenario/robot/mass_kg', label: 'Robot mass [kg]', hint: 'empty: the preset’s' },
  { id: 'soil', pointer: '/scenario/soil', label: 'Soil' },
  { id: 'implement', pointer: '/scenario/implement', label: 'Implement' },
  { id: 'depth_mode', pointer: null, label: 'Depth is' },
  { id: 'depth_m', pointer: null, label: 'Tine depth [m]', hint: 'e.g. 0.10' },
  { id: 'speed_kmh', pointer: '/scenario/cycle/speed_kmh', label: 'Target speed [km/h]' },
  { id: 'distance_m', pointer: '/scenario/cycle/distance_m', label: 'Cycle distance [m]', hint: 'the main cycle’s length' },
  { id: 'p_gain', pointer: '/p_gain', label: 'P gain', hint: '“auto”: the lowest gain that reaches the speed; or a number' },
  { id: 'series_interval_s', pointer: '/output/series_interval_s', label: 'Series interval [s]', hint: 'empty: no time series' },
  { id: 'overrides', pointer: '/scenario', label: 'Scenario overrides (JSON)', hint: 'merged into the scenario, e.g. {"options": {"tine_angle": "corrected"}}' },
];

/** The pointer of the depth field: a target (actual, calibrated) or a set depth. */
function depthPointer(mode) {
  return mode === 'target' ? '/target_depth_m' : '/scenario/implement/set_depth_m';
}

/** The field an error pointer belongs to: the field with the longest pointer that prefixes it. */
export function fieldFor(pointer, fields) {
  const p = String(pointer || '').replace(/^\/inputs(?=\/|$)/, '');
  let best = null;
  for (const f of fields) {
    if (!f.pointer) continue;
    if (p === f.pointer || p.startsWith(`${f.pointer}/`)) {
      if (!best || f.pointer.length > best.pointer.length) best = f;
    }
  }
  return best;
}

/** Merges `over` into `base`, object by object (as the API's patches merge). */
function merge(base, over) {
  for (const [k, v] of Object.entries(over)) {
    if (v && typeof v === 'object' && !Array.isArray(v) && base[k] && typeof base[k] === 'object' && !Array.isArray(base[k])) {
      merge(base[k], v);
    } else {
      base[k] = v;
    }
  }
  return base;
}

/** A number input's value, or undefined when empty. */
function number(form, name) {
  const v = String(form.get(name) ?? '').trim();
  return v === '' ? undefined : Number(v);
}

/** The SimulateRequest the form describes; a `{field, reason}` error for unparsable input. */
export function buildRequest(form) {
  const robot = form.get('robot');
  const mass = number(form, 'mass_kg');
  const implement = form.get('implement');
  const mode = form.get('depth_mode');
  const depth = number(form, 'depth_m');
  const scenario = {
    robot: mass === undefined ? robot : { preset: robot, mass_kg: mass },
    soil: form.get('soil'),
    implement: mode === 'set' && depth !== undefined ? { preset: implement, set_depth_m: depth } : implement,
    cycle: {},
  };
  const speed = number(form, 'speed_kmh');
  if (speed !== undefined) scenario.cycle.speed_kmh = speed;
  const distance = number(form, 'distance_m');
  if (distance !== undefined) scenario.cycle.distance_m = distance;
  const overrides = String(form.get('overrides') || '').trim();
  if (overrides) {
    let o;
    try {
      o = JSON.parse(overrides);
    } catch (e) {
      throw { field: 'overrides', reason: `is not JSON: ${e.message}` };
    }
    if (!o || typeof o !== 'object' || Array.isArray(o)) throw { field: 'overrides', reason: 'must be a JSON object' };
    merge(scenario, o);
  }
  const request = { scenario };
  if (mode === 'target' && depth !== undefined) request.target_depth_m = depth;
  const gain = String(form.get('p_gain') || '').trim();
  if (gain !== '') request.p_gain = gain === 'auto' ? 'auto' : Number(gain);
  const interval = number(form, 'series_interval_s');
  request.output = { series_interval_s: interval === undefined ? null : interval };
  return request;
}

function field(f, control) {
  return h('div', { class: 'field', id: `field-${f.id}` },
    h('label', { for: f.id }, f.label),
    control,
    f.hint ? h('p', { class: 'hint', id: `hint-${f.id}` }, f.hint) : null,
    h('p', { class: 'field-error', id: `error-${f.id}`, 'aria-live': 'polite' }));
}

function options(names, selected) {
  return names.map((n) => h('option', { value: n, selected: n === selected }, words(n)));
}

export async function newJobView(main) {
  replace(main, h('h1', {}, 'New simulation'), h('p', {}, 'Loading the presets…'));
  const catalog = await get('/presets');
  const robots = Object.keys(catalog.robots || {});
  const soils = Object.keys(catalog.soils || {});
  const implementsList = Object.keys(catalog.implements || {});
  const cycle = (catalog.cycles || {}).paper || Object.values(catalog.cycles || {})[0] || {};
  const byId = Object.fromEntries(FIELDS.map((f) => [f.id, f]));
  const described = (id) => [byId[id].hint ? `hint-${id}` : '', `error-${id}`].filter(Boolean).join(' ');
  const input = (id, attrs) => h('input', { id, name: id, 'aria-describedby': described(id), ...attrs });

  const summary = h('div', { class: 'form-errors', id: 'form-errors', role: 'alert', tabindex: '-1' });
  const form = h('form', { class: 'job-form', novalidate: true, 'aria-describedby': 'form-errors' },
    h('fieldset', {}, h('legend', {}, 'Robot and soil'),
      field(byId.robot, h('select', { id: 'robot', name: 'robot', 'aria-describedby': described('robot') }, options(robots, 'awd'))),
      field(byId.mass_kg, input('mass_kg', { type: 'number', step: 'any', inputmode: 'decimal' })),
      field(byId.soil, h('select', { id: 'soil', name: 'soil', 'aria-describedby': described('soil') }, options(soils, 'clayey_loam')))),
    h('fieldset', {}, h('legend', {}, 'Implement and depth'),
      field(byId.implement, h('select', { id: 'implement', name: 'implement', 'aria-describedby': described('implement') }, options(implementsList, 'paper_harrow'))),
      field(byId.depth_mode, h('select', { id: 'depth_mode', name: 'depth_mode', 'aria-describedby': described('depth_mode') },
        h('option', { value: 'target' }, 'the actual average depth (tilth calibrates the set depth)'),
        h('option', { value: 'set' }, 'the set depth at nominal height (used as it is)'))),
      field(byId.depth_m, input('depth_m', { type: 'number', step: 'any', inputmode: 'decimal', value: '0.10' }))),
    h('fieldset', {}, h('legend', {}, 'Cycle and controller'),
      field(byId.speed_kmh, input('speed_kmh', { type: 'number', step: 'any', inputmode: 'decimal', value: cycle.speed_kmh ?? 8 })),
      field(byId.distance_m, input('distance_m', { type: 'number', step: 'any', inputmode: 'decimal', value: cycle.distance_m ?? 100 })),
      field(byId.p_gain, input('p_gain', { type: 'text', value: 'auto', autocomplete: 'off' }))),
    h('fieldset', {}, h('legend', {}, 'Output and overrides'),
      field(byId.series_interval_s, input('series_interval_s', { type: 'number', step: 'any', inputmode: 'decimal', value: '0.05' })),
      field(byId.overrides, h('textarea', { id: 'overrides', name: 'overrides', rows: 3, spellcheck: 'false', 'aria-describedby': described('overrides') }))),
    h('p', { class: 'actions' }, h('button', { type: 'submit', id: 'submit' }, 'Start simulation')));

  replace(main,
    h('h1', {}, 'New simulation'),
    h('p', {}, 'One robot, one soil, one depth and speed. The presets are the study’s; any field can be overridden.'),
    summary, form);

  function clearErrors() {
    summary.replaceChildren();
    for (const el of form.querySelectorAll('.field-error')) el.replaceChildren();
    for (const el of form.querySelectorAll('[aria-invalid]')) el.removeAttribute('aria-invalid');
  }

  /** Shows each error at its field; those without one in the summary. Focuses the first. */
  function showErrors(errors) {
    const mode = form.elements.depth_mode.value;
    const fields = FIELDS.map((f) => (f.id === 'depth_m' ? { ...f, pointer: depthPointer(mode) } : f));
    const loose = [];
    let first = null;
    for (const e of errors) {
      const f = e.field ? byId[e.field] : fieldFor(e.pointer, fields);
      const text = `${e.reason}${e.code ? ` (${e.code})` : ''}`;
      if (!f) { loose.push(`${e.pointer}: ${text}`); continue; }
      const slot = form.querySelector(`#error-${f.id}`);
      slot.append(h('span', { 'data-pointer': e.pointer || '' }, text));
      const control = form.elements[f.id];
      control.setAttribute('aria-invalid', 'true');
      first = first || control;
    }
    const n = errors.length;
    summary.append(h('p', {}, `The request has ${n} problem${n === 1 ? '' : 's'}${loose.length ? ':' : '; each is shown at its field.'}`));
    if (loose.length) summary.append(h('ul', {}, loose.map((l) => h('li', {}, l))));
    (first || summary).focus?.();
  }

  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    clearErrors();
    const data = new FormData(form);
    let request;
    try {
      request = buildRequest(data);
    } catch (e) {
      if (e.field) return showErrors([e]);
      throw e;
    }
    const button = form.querySelector('#submit');
    button.disabled = true;
    try {
      const status = await execute('simulate', request);
      location.hash = `#/jobs/${encodeURIComponent(status.jobID)}`;
    } catch (e) {
      if (e instanceof ApiError && e.errors.length) showErrors(e.errors);
      else summary.append(h('p', {}, `The job could not be started: ${e.message}`));
    } finally {
      button.disabled = false;
    }
  });
}
