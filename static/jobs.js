// Jobs: every job with its live status and progress, filters, links to each job.

import { h, replace, time, badge } from './dom.js';
import { get, finished } from './api.js';

const PROCESSES = ['simulate', 'study', 'wheel-curve'];
const STATUSES = ['accepted', 'running', 'successful', 'failed', 'dismissed'];

/** A <select> with an "any" option. */
function select(id, label, options, value) {
  return h('div', { class: 'field' },
    h('label', { for: id }, label),
    h('select', { id, name: id },
      h('option', { value: '' }, 'any'),
      options.map((o) => h('option', { value: o, selected: o === value }, o))));
}

/** A job's row: id (a link), process, status, progress, message, times. */
export function jobRow(j) {
  return h('tr', { 'data-job': j.jobID },
    h('th', { scope: 'row' }, h('a', { href: `#/jobs/${encodeURIComponent(j.jobID)}` }, j.jobID)),
    h('td', {}, j.processID),
    h('td', {}, badge(j.status)),
    h('td', {}, h('progress', { max: 100, value: j.progress ?? 0, 'aria-label': `progress of ${j.jobID}` }),
      ` ${j.progress ?? 0} %`),
    h('td', { class: 'message' }, j.message || ''),
    h('td', {}, time(j.created)),
    h('td', {}, time(j.updated)));
}

/** A table of jobs (or a sentence when there are none). */
export function jobTable(jobs, empty) {
  if (!jobs.length) return h('p', { class: 'empty' }, empty);
  return h('div', { class: 'scroll' }, h('table', { class: 'jobs' },
    h('caption', {}, `${jobs.length} job${jobs.length === 1 ? '' : 's'}, newest first`),
    h('thead', {}, h('tr', {}, ['job', 'process', 'status', 'progress', 'message', 'created', 'updated']
      .map((c) => h('th', { scope: 'col' }, c)))),
    h('tbody', {}, jobs.map(jobRow))));
}

export async function jobsView(main) {
  const params = new URLSearchParams(location.hash.split('?')[1] || '');
  const filters = h('form', { class: 'filters', role: 'search', 'aria-label': 'Filter jobs' },
    select('process', 'Process', PROCESSES, params.get('process') || ''),
    select('status', 'Status', STATUSES, params.get('status') || ''),
    h('div', { class: 'field' },
      h('label', { for: 'limit' }, 'Show at most'),
      h('input', { id: 'limit', name: 'limit', type: 'number', min: 1, max: 1000, value: params.get('limit') || 50 })),
    h('button', { type: 'submit' }, 'Apply'));
  const list = h('div', { id: 'job-list', 'aria-live': 'polite' }, h('p', {}, 'Loading jobs…'));
  replace(main,
    h('section', { class: 'intro' },
      h('h1', {}, 'Jobs'),
      h('p', {}, 'tilth simulates a compact battery-electric robot pulling a tine harrow over soft soil: ',
        'whether it can do the job at a depth and speed, and what that costs in Wh/km, kWh/ha and hectares per charge.'),
      h('p', { class: 'actions' },
        h('a', { class: 'button', href: '#/new' }, 'New simulation'),
        h('a', { class: 'button secondary', href: '#/studies' }, 'Run the paper study'))),
    filters, list);

  let timer = null;
  let stopped = false;
  async function load() {
    const form = new FormData(filters);
    const q = new URLSearchParams();
    for (const k of ['process', 'status', 'limit']) if (form.get(k)) q.set(k, form.get(k));
    try {
      const body = await get(`/jobs?${q}`);
      if (stopped) return;
      replace(list, jobTable(body.jobs || [],
        'No jobs yet. Start one with “New simulation”, or run the paper study under “Studies”.'));
      const live = (body.jobs || []).some((j) => !finished(j.status));
      timer = setTimeout(load, live ? 1000 : 5000);
    } catch (e) {
      if (stopped) return;
      replace(list, h('p', { class: 'error', role: 'alert' }, `Could not list the jobs: ${e.message}`));
      timer = setTimeout(load, 5000);
    }
  }
  filters.addEventListener('submit', (ev) => {
    ev.preventDefault();
    clearTimeout(timer);
    load();
  });
  load();
  return () => { stopped = true; clearTimeout(timer); };
}

