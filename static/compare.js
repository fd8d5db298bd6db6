// Compare: pick finished simulations and overlay one channel of their time series.

import { h, replace, time, words } from './dom.js';
import { get, plots, compareUrl } from './api.js';
import { plotFigure } from './detail.js';

/** The concrete channel names: per-row channels for rows 1 and 2 (the study's harrow). */
function channelNames(channels) {
  const out = [];
  for (const c of channels) {
    if (c.name === 'time_s') continue;
    if (c.per_tine_row) for (const row of [1, 2]) out.push({ ...c, name: c.name.replace('{row}', row) });
    else out.push(c);
  }
  return out;
}

export async function compareView(main) {
  const [body, catalog] = await Promise.all([get('/jobs?process=simulate&status=successful&limit=100'), plots()]);
  const jobs = body.jobs || [];
  const channels = channelNames(catalog.channels || []);
  const result = h('div', { id: 'comparison', 'aria-live': 'polite' });
  if (!jobs.length) {
    replace(main, h('h1', {}, 'Compare'), h('p', { class: 'empty' }, 'No finished simulation yet: start one under “New simulation”.'));
    return null;
  }
  const form = h('form', { class: 'job-form' },
    h('fieldset', { class: 'checks' }, h('legend', {}, 'Simulations'),
      jobs.map((j, i) => h('label', {}, h('input', { type: 'checkbox', name: 'jobs', value: j.jobID, checked: i < 2 }),
        ` ${j.jobID} `, h('span', { class: 'hint' }, `(${time(j.created)}${j.message ? `, ${j.message}` : ''})`)))),
    h('div', { class: 'field' }, h('label', { for: 'channel' }, 'Channel'),
      h('select', { id: 'channel', name: 'channel' },
        channels.length
          ? channels.map((c) => h('option', { value: c.name, selected: c.name === 'speed_kmh' }, `${words(c.name)} [${c.unit}] — ${c.description}`))
          : h('option', { value: 'speed_kmh' }, 'speed kmh'))),
    h('p', { class: 'actions' }, h('button', { type: 'submit' }, 'Overlay')));
  replace(main, h('h1', {}, 'Compare'), h('p', {}, 'One channel of several simulations on one plot, each line labelled with its job.'), form, result);
  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    const f = new FormData(form);
    const picked = f.getAll('jobs');
    if (!picked.length) {
      replace(result, h('p', { class: 'error', role: 'alert' }, 'Pick at least one simulation.'));
      return;
    }
    const channel = f.get('channel');
    replace(result, plotFigure(compareUrl(picked, channel), `${words(channel)}: ${picked.join(', ')}`, `${channel} of jobs ${picked.join(', ')}`));
  });
  return null;
}
