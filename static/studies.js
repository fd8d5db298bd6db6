// Studies: start the paper's 120-case study or a grid of cases, and list the studies; a study's
// page (the job detail) shows the matrix filling in, then the report.

import { h, replace, words } from './dom.js';
import { get, execute, ApiError } from './api.js';
import { jobTable } from './jobs.js';
import { fieldFor } from './newjob.js';

/** Numbers from a comma-separated list ("0.05, 0.1"); NaN for a word that is not one. */
function numbers(text) {
  return String(text || '').split(',').map((s) => s.trim()).filter(Boolean).map(Number);
}

function checkboxes(name, legend, values, checked) {
  return h('fieldset', { class: 'checks', id: `field-${name}` }, h('legend', {}, legend),
    values.map((v) => h('label', {}, h('input', { type: 'checkbox', name, value: v, checked: checked.includes(v) }), ` ${words(v)}`)),
    h('p', { class: 'field-error', id: `error-${name}`, 'aria-live': 'polite' }));
}

function textField(id, label, value, hint) {
  return h('div', { class: 'field', id: `field-${id}` },
    h('label', { for: id }, label),
    h('input', { id, name: id, type: 'text', value, 'aria-describedby': `hint-${id} error-${id}` }),
    h('p', { class: 'hint', id: `hint-${id}` }, hint),
    h('p', { class: 'field-error', id: `error-${id}`, 'aria-live': 'polite' }));
}

const GRID_FIELDS = [
  { id: 'robots', pointer: '/grid/robots' },
  { id: 'soils', pointer: '/grid/soils' },
  { id: 'target_depths_m', pointer: '/grid/target_depths_m' },
  { id: 'speeds_kmh', pointer: '/grid/speeds_kmh' },
];

export async function studiesView(main) {
  const catalog = await get('/presets');
  const robots = Object.keys(catalog.robots || {});
  const soils = Object.keys(catalog.soils || {});
  const message = h('div', { role: 'alert', class: 'form-errors', tabindex: '-1' });
  const paper = h('button', { type: 'button', id: 'start-paper' }, 'Run the paper study (120 cases)');
  const grid = h('form', { class: 'job-form', novalidate: true },
    checkboxes('robots', 'Robots', robots, ['rwd2', 'awd']),
    checkboxes('soils', 'Soils', soils, ['clayey_loam']),
    textField('target_depths_m', 'Actual tine depths [m]', '0.05, 0.15', 'comma-separated; each case calibrates its set depth'),
    textField('speeds_kmh', 'Target speeds [km/h]', '6, 10', 'comma-separated'),
    h('p', { class: 'actions' }, h('button', { type: 'submit' }, 'Start the grid study')));
  const list = h('div', { 'aria-live': 'polite' }, h('p', {}, 'Loading studies…'));
  replace(main,
    h('h1', {}, 'Studies'),
    h('p', {}, 'A study runs many calibrated cases and shows them together: the success matrix (rows depth, columns speed, per robot and soil), Wh/km box plots, the depth and speed trends and, for the paper’s study, every published figure beside tilth’s.'),
    message,
    h('section', {}, h('h2', {}, 'The paper’s study'),
      h('p', {}, '5 robots × 2 soils × 5/10/15 cm × 4/6/8/10 km/h, each case with its lowest succeeding gain; about a minute and a half on two cores.'),
      paper),
    h('section', {}, h('h2', {}, 'A grid'), grid),
    h('section', {}, h('h2', {}, 'Studies so far'), list));

  async function start(inputs) {
    message.replaceChildren();
    for (const el of main.querySelectorAll('.field-error')) el.replaceChildren();
    try {
      const s = await execute('study', inputs);
      location.hash = `#/jobs/${encodeURIComponent(s.jobID)}`;
    } catch (e) {
      const loose = [];
      for (const err of e instanceof ApiError ? e.errors : []) {
        const f = fieldFor(err.pointer, GRID_FIELDS);
        if (f) main.querySelector(`#error-${f.id}`).append(h('span', {}, err.reason));
        else loose.push(`${err.pointer}: ${err.reason}`);
      }
      message.append(h('p', {}, `The study could not be started: ${e.message}`));
      if (loose.length) message.append(h('ul', {}, loose.map((l) => h('li', {}, l))));
      message.focus();
    }
  }
  paper.addEventListener('click', () => start({ paper: {} }));
  grid.addEventListener('submit', (ev) => {
    ev.preventDefault();
    const f = new FormData(grid);
    start({ grid: {
      robots: f.getAll('robots'),
      soils: f.getAll('soils'),
      target_depths_m: numbers(f.get('target_depths_m')),
      speeds_kmh: numbers(f.get('speeds_kmh')),
    } });
  });

  let timer = null;
  let stopped = false;
  async function load() {
    try {
      const body = await get('/jobs?process=study&limit=20');
      if (stopped) return;
      replace(list, jobTable(body.jobs || [], 'No study yet.'));
    } catch (e) {
      if (!stopped) replace(list, h('p', { class: 'error' }, `Could not list the studies: ${e.message}`));
    }
    if (!stopped) timer = setTimeout(load, 3000);
  }
  load();
  return () => { stopped = true; clearTimeout(timer); };
}
