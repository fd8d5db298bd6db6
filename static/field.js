// Field plans (the field-plan process): a job's summary, energy and hours tables, the map and
// the speed trade-off; and a form that starts a plan from a FieldPlanRequest in JSON.

import { h, replace, num, table, words } from './dom.js';
import { API, execute, plotUrl, ApiError } from './api.js';
import { plotFigure } from './detail.js';

/** A small field in local metres: what the form starts with. */
export const EXAMPLE = {
  boundary: { type: 'Polygon', coordinates: [[[0, 0], [100, 0], [100, 200], [0, 200], [0, 0]]] },
  crs: 'local_m',
  scenario: { robot: 'awd', soil: 'clayey_loam' },
  target_depth_m: 0.1,
  speed_kmh: 'auto',
  speed_search: { min_kmh: 4, max_kmh: 10, step_kmh: 2, objective: 'energy' },
  headland_passes: 2,
  charging: { charger_power_kw: 3 },
  robots: 2,
};

/** The summary of a plan as a definition list, and its energy and hours as tables. */
export function fieldSummary(s) {
  const rows = [
    ['field', `${num(s.field_area_ha, 2)} ha (${num(s.workable_area_ha, 2)} ha inside ${s.headland_passes} headland passes)`],
    ['worked', `${num(s.worked_area_ha, 2)} ha (overlap ${num(s.overlap_ha, 3)} ha)`],
    ['swaths', `${s.swaths} at ${num(s.swath_angle_deg, 1)}°, ${num(s.working_width_m, 2)} m wide, ${s.turns} turns`],
    ['working speed', `${num(s.working_speed_kmh, 1)} km/h`],
    ['robots', String(s.robots)],
    ['charges', String(s.charges)],
    ['total energy', `${num(s.energy.total_kwh, 2)} kWh (${num(s.energy_kwh_per_ha, 2)} kWh/ha)`],
    ['area per charge', `${num(s.area_per_charge_ha, 2)} ha (pack ${num(s.pack_energy_kwh, 2)} kWh)`],
    ['finish', `${num(s.finish_h, 2)} h`],
    ['field capacity', `${num(s.effective_field_capacity_ha_per_h, 3)} ha/h`],
    ['field efficiency', `${num(100 * s.field_efficiency, 1)} %`],
  ];
  if (s.deadline_met !== undefined && s.deadline_met !== null) {
    rows.push(['deadline', s.deadline_met ? 'met' : `not met even with ${s.robots} robots`]);
  }
  const e = s.energy;
  const hrs = s.hours;
  return h('section', { class: 'summary', 'aria-labelledby': 'field-summary-h' },
    h('h2', { id: 'field-summary-h' }, 'Summary'),
    h('dl', { class: 'metrics' }, rows.map(([k, v]) => [h('dt', {}, k), h('dd', {}, v)])),
    table('Energy and time by category', ['category', 'kWh', 'h', 'km'], [
      ['working passes', num(e.working_kwh, 3), num(hrs.working_h, 3), num(s.working_distance_km, 3)],
      ['swath ends (stop and restart)', num(e.swath_ends_kwh, 3), '', ''],
      ['turns', num(e.turning_kwh, 3), num(hrs.turning_h, 3), num(s.turning_distance_km, 3)],
      ['transport', num(e.transport_kwh, 3), num(hrs.transport_h, 3), num(s.transport_distance_km, 3)],
      ['charging', '', num(hrs.charging_h, 3), ''],
      ['total', num(e.total_kwh, 3), num(hrs.total_h, 3), ''],
    ], { class: 'numbers' }));
}

/** A field-plan job's results: summary, plots, the speed trade-off, its simulate jobs. */
export function fieldPlanResults(el, id, doc) {
  const tradeoff = doc.speed_tradeoff || [];
  const sims = doc.simulations || [];
  el.append(
    fieldSummary(doc.summary),
    h('section', { 'aria-labelledby': 'field-plots-h', class: 'plots' }, h('h2', { id: 'field-plots-h' }, 'Plots'),
      plotFigure(plotUrl(id, 'field_map'), 'The legs of every robot, coloured by state of charge', `Map of the plan of job ${id}`),
      tradeoff.length ? plotFigure(plotUrl(id, 'speed_tradeoff'), 'Energy and finishing time against the working speed', `Speed trade-off of job ${id}`) : null),
    tradeoff.length ? table('Speeds tried', ['km/h', 'feasible', 'kWh', 'finish h', 'robots'],
      tradeoff.map((p) => [num(p.speed_kmh, 1), p.feasible ? 'yes' : `no: ${p.reason || ''}`, num(p.total_energy_kwh, 2), num(p.finish_h, 2), p.robots ?? '–']),
      { class: 'numbers' }) : null,
    h('section', { 'aria-labelledby': 'field-sims-h' }, h('h2', { id: 'field-sims-h' }, `Simulations (${sims.length})`),
      h('ul', {}, sims.map((s) => {
        const child = s.job.split('/').pop();
        return h('li', {}, h('a', { href: `#/jobs/${encodeURIComponent(child)}` }, child), ` ${s.request_hash}`);
      }))),
    h('section', { 'aria-labelledby': 'field-approx-h' }, h('h2', { id: 'field-approx-h' }, 'Approximations'),
      h('ul', {}, (doc.approximations || []).map((a) => h('li', {}, a)))),
    h('p', {}, h('a', { href: `${API}/jobs/${encodeURIComponent(id)}/results`, download: `${id}-field-plan.json` }, 'Plan with its GeoJSON (JSON)')));
}

/** The form: a FieldPlanRequest as JSON; the API's errors are listed by the field they name. */
export function fieldPlanView(main) {
  const text = h('textarea', { id: 'field-request', name: 'field-request', rows: 22, cols: 80, spellcheck: 'false', 'aria-describedby': 'field-hint' });
  text.value = JSON.stringify(EXAMPLE, null, 2);
  const errors = h('div', { class: 'form-errors', id: 'field-errors', role: 'alert', tabindex: '-1' });
  const form = h('form', { class: 'job-form', novalidate: true },
    h('label', { for: 'field-request' }, 'Field plan request (JSON, as `tilth field --request`)'),
    h('p', { id: 'field-hint', class: 'hint' }, 'boundary (GeoJSON Polygon or MultiPolygon; crs wgs84 or local_m), scenario, target_depth_m, speed_kmh (a number or "auto"), robots or deadline, charging …'),
    text,
    h('p', { class: 'actions' }, h('button', { type: 'submit', id: 'field-submit' }, 'Start field plan')));
  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    replace(errors);
    let inputs;
    try {
      inputs = JSON.parse(text.value);
    } catch (e) {
      errors.append(h('p', {}, `The request is not JSON: ${e.message}`));
      errors.focus();
      return;
    }
    try {
      const status = await execute('field-plan', inputs);
      location.hash = `#/jobs/${encodeURIComponent(status.jobID)}`;
    } catch (e) {
      if (!(e instanceof ApiError)) throw e;
      errors.append(h('p', {}, e.message));
      if (e.errors.length) {
        errors.append(h('ul', {}, e.errors.map((f) => h('li', {}, h('code', {}, f.pointer), ` ${words(f.code)}: ${f.reason}`))));
      }
      errors.focus();
    }
  });
  replace(main, h('h1', {}, 'New field plan'), errors, form);
}
