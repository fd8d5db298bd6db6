// Job detail: live status until the job ends, then what it found — a simulation's verdict,
// energy metrics, losses and plots; a study's matrices, box plots, trends and the paper
// comparison; a wheel curve's plot — with downloads.

import { h, replace, num, time, badge, words, table } from './dom.js';
import { API, get, dismiss, plotUrl, finished, plots, ApiError } from './api.js';
import { fieldPlanResults } from './field.js';

/** A plot as an image with a caption and a link to the SVG. */
export function plotFigure(src, title, alt) {
  const img = h('img', { src, alt, loading: 'lazy', width: 800 });
  const figure = h('figure', { class: 'plot' }, img,
    h('figcaption', {}, title, ' · ', h('a', { href: src }, 'SVG')));
  // A plot the server cannot draw answers with a problem document: show why instead.
  img.addEventListener('error', async () => {
    let why = 'the plot could not be loaded';
    try {
      const r = await fetch(src, { headers: { Accept: 'application/problem+json' } });
      const p = await r.json();
      why = p.detail || p.title || why;
    } catch (_) { /* keep the general sentence */ }
    img.replaceWith(h('p', { class: 'plot-missing' }, `${title}: ${why}`));
  });
  return figure;
}

function statusBlock(j) {
  return h('div', { class: 'status', 'aria-live': 'polite' },
    h('p', {}, badge(j.status), ' ', j.message || ''),
    h('p', {}, h('progress', { max: 100, value: j.progress ?? 0, 'aria-label': 'progress' }), ` ${j.progress ?? 0} %`),
    h('p', { class: 'times' }, `created ${time(j.created)}`, j.finished ? ` · finished ${time(j.finished)}` : ''));
}

/** The summary of a simulation's outcome: verdict first, then what it cost. */
export function simulationSummary(result) {
  const o = result.outcome;
  const c = o.main_cycle;
  const verdict = o.success
    ? h('p', { class: 'verdict ok' }, '✓ The robot did the job.')
    : h('p', { class: 'verdict failed' }, `✗ The robot could not do the job: ${words(o.failure?.reason)}. `, o.failure?.detail || '');
  const rows = [
    ['energy consumption', c ? `${num(c.energy_consumption_wh_per_km, 1)} Wh/km` : '– (failed run)'],
    ['per hectare', c ? `${num(c.energy_consumption_kwh_per_ha, 2)} kWh/ha` : '–'],
    ['area per charge', c ? `${num(c.area_per_charge_ha, 2)} ha` : '–'],
    ['time to target speed', o.time_to_target_s != null ? `${num(o.time_to_target_s, 1)} s` : 'never reached'],
    ['peak speed', o.peak_speed_kmh != null ? `${num(o.peak_speed_kmh, 2)} km/h` : '–'],
    ['P gain', num(o.p_gain, 2)],
    ['set depth', `${num(result.calibration?.set_depth_m, 3)} m`],
    ['actual tine depth (constant speed)', o.constant_speed ? `${num(o.constant_speed.tine_depth_m, 3)} m` : '–'],
    ['simulated time', `${num(o.simulated_time_s, 1)} s`],
  ];
  return h('section', { class: 'summary', 'aria-labelledby': 'summary-h' },
    h('h2', { id: 'summary-h' }, 'Summary'), verdict,
    h('dl', { class: 'metrics' }, rows.map(([k, v]) => [h('dt', {}, k), h('dd', {}, v)])));
}

/** The loss breakdown as a table: Wh and Wh/km per category, and the total. */
export function lossTable(c) {
  if (!c) return h('p', {}, 'A failed run has no loss breakdown.');
  const names = Object.keys(c.losses_per_km).map((k) => k.replace(/_wh_per_km$/, ''));
  const rows = names.map((n) => [words(n), num(c.losses[`${n}_wh`], 3), num(c.losses_per_km[`${n}_wh_per_km`], 1)]);
  const total = names.reduce((s, n) => s + c.losses_per_km[`${n}_wh_per_km`], 0);
  rows.push(['total', num(names.reduce((s, n) => s + c.losses[`${n}_wh`], 0), 3), num(total, 1)]);
  return table('Energy losses over the main cycle', ['loss', 'Wh', 'Wh/km'], rows, { class: 'numbers' });
}

async function simulationResults(el, id, doc) {
  const result = doc.result;
  const catalog = await plots();
  const names = catalog.plots.filter((p) => p.source === 'simulation');
  append(el, [
    simulationSummary(result),
    h('section', { 'aria-labelledby': 'losses-h' }, h('h2', { id: 'losses-h' }, 'Losses'), lossTable(result.outcome.main_cycle)),
    h('section', { 'aria-labelledby': 'downloads-h' }, h('h2', { id: 'downloads-h' }, 'Downloads'),
      h('ul', { class: 'downloads' },
        h('li', {}, h('a', { href: `${API}/jobs/${encodeURIComponent(id)}/series?format=csv`, download: `${id}-series.csv` }, 'Time series (CSV)')),
        h('li', {}, h('a', { href: `${API}/jobs/${encodeURIComponent(id)}/series?format=json` }, 'Time series (JSON)')),
        h('li', {}, h('a', { href: `${API}/jobs/${encodeURIComponent(id)}/results`, download: `${id}-result.json` }, 'Result (JSON)')))),
    h('section', { 'aria-labelledby': 'plots-h', class: 'plots' }, h('h2', { id: 'plots-h' }, 'Plots'),
      names.length ? names.map((p) => plotFigure(plotUrl(id, p.name), p.title, `${p.title} of job ${id}`))
        : h('p', {}, 'The server lists no plots.')),
  ]);
}

function append(el, nodes) {
  for (const n of nodes) el.append(n);
}

/** A study's report: success, matrices and box plots, trends, ranges, the paper comparison. */
export function studyReport(id, report, live) {
  const bust = live ? `?t=${Date.now()}` : '';
  const trends = report.trends.map((t) => {
    const unit = (v) => (t.factor === 'depth_m' ? `${num(100 * v, 0)} cm` : `${v} km/h`);
    return [t.factor === 'depth_m' ? 'depth' : 'speed', words(t.soil ?? 'both'), unit(t.from), unit(t.to),
      t.change_percent == null ? '–' : `${t.change_percent >= 0 ? '+' : ''}${num(t.change_percent, 1)} %`, String(t.pairs)];
  });
  const ranges = report.ranges.map((r) => [words(r.soil),
    `${num(r.energy_consumption_min_kwh_per_ha, 2)} – ${num(r.energy_consumption_max_kwh_per_ha, 2)}`,
    `${num(r.area_per_charge_min_ha, 2)} – ${num(r.area_per_charge_max_ha, 2)}`]);
  const out = [
    h('p', {}, `${report.successes} of ${report.cases} cases successful.`),
    h('section', { class: 'plots' }, h('h2', {}, 'Success matrices'),
      plotFigure(plotUrl(id, 'success_matrix') + bust, 'Success matrix: Wh/km per case, ✗ failed with the reason', 'Success matrices of the study'),
      h('h2', {}, 'Energy consumption'),
      plotFigure(plotUrl(id, 'box_plot') + bust, 'Wh/km per robot and soil', 'Box plots of Wh/km per robot and soil')),
    h('section', {}, h('h2', {}, 'Trends'),
      table('Average change of Wh/km between cases that differ in one factor', ['factor', 'soil', 'from', 'to', 'average change', 'pairs'], trends, { class: 'numbers' }),
      table('kWh/ha and hectares per charge', ['soil', 'kWh/ha', 'ha per charge'], ranges, { class: 'numbers' })),
  ];
  const p = report.paper;
  if (p) {
    const rows = p.rows.map((r) => [r.statement, r.published, r.tilth,
      r.difference == null ? '–' : `${num(r.difference, 1)} ${r.difference_unit}`,
      r.within_tolerance ? 'within tolerance' : (r.accepted ? 'accepted difference' : 'outside tolerance'),
      r.accepted ? r.accepted.why : '']);
    out.push(h('section', {}, h('h2', {}, 'Comparison with the paper'),
      h('p', {}, `Source: ${p.source}`),
      h('div', { class: 'scroll' }, table('Each published figure beside tilth’s', ['statement', 'published', 'tilth', 'difference', 'verdict', 'why the difference is accepted'], rows, { class: 'paper' })),
      h('h3', {}, 'Cells whose success differs from the paper’s matrix'),
      p.matrix_differences.length
        ? h('ul', {}, p.matrix_differences.map((c) => h('li', {},
          `${c.robot.toUpperCase()} on ${words(c.soil)}, ${num(100 * c.depth_m, 0)} cm, ${c.speed_kmh} km/h: paper ${c.published_success ? 'success' : 'failure'}, tilth ${c.tilth_success ? 'success' : 'failure'}`,
          c.known ? ` — known difference: ${c.known}` : ' — not a known difference')))
        : h('p', {}, 'none')));
  }
  return out;
}

async function results(el, j) {
  let doc;
  try {
    doc = await get(`/jobs/${encodeURIComponent(j.jobID)}/results`);
  } catch (e) {
    if (e instanceof ApiError) {
      el.append(h('section', { class: 'problem' }, h('h2', {}, 'Why the job failed'),
        h('p', {}, e.problem?.title || ''), h('p', {}, e.message)));
      return;
    }
    throw e;
  }
  if (j.processID === 'simulate' && doc.result) return simulationResults(el, j.jobID, doc);
  if (j.processID === 'study' && doc.report) {
    append(el, studyReport(j.jobID, doc.report, false));
    el.append(h('p', {}, h('a', { href: `${API}/jobs/${encodeURIComponent(j.jobID)}/results`, download: `${j.jobID}-study.json` }, 'Study results (JSON)')));
    return;
  }
  if (j.processID === 'field-plan' && doc.summary) return fieldPlanResults(el, j.jobID, doc);
  if (j.processID === 'wheel-curve' && doc.curve) {
    el.append(plotFigure(plotUrl(j.jobID, 'wheel_curve'), 'Wheel rig', 'Longitudinal force, torque and sinkage against slip'));
    return;
  }
  el.append(h('pre', {}, JSON.stringify(doc, null, 2)));
}

export async function detailView(main, id) {
  const head = h('div');
  const body = h('div', { id: 'job-results' });
  replace(main, h('p', { class: 'crumbs' }, h('a', { href: '#/jobs' }, '← all jobs')),
    h('h1', {}, `Job ${id}`), head, body);
  let timer = null;
  let stopped = false;
  let shown = false;
  async function poll() {
    try {
      const j = await get(`/jobs/${encodeURIComponent(id)}`);
      if (stopped) return;
      const cancel = !finished(j.status)
        ? h('button', { type: 'button', class: 'secondary', onclick: async () => { await dismiss(id).catch(() => {}); poll(); } }, 'Cancel the job')
        : null;
      replace(head, h('p', {}, `Process: ${j.processID}`), statusBlock(j), cancel);
      if (!finished(j.status)) {
        if (j.processID === 'study') {
          // The matrix fills in as the cases finish (the server draws the finished ones).
          replace(body, h('section', { class: 'plots' }, h('h2', {}, 'Success matrix so far'),
            plotFigure(`${plotUrl(id, 'success_matrix')}?t=${Date.now()}`, 'Finished cases', 'Success matrix of the finished cases')));
        }
        timer = setTimeout(poll, j.processID === 'study' ? 3000 : 700);
      } else if (!shown) {
        shown = true;
        replace(body);
        await results(body, j);
      }
    } catch (e) {
      if (stopped) return;
      replace(head, h('p', { class: 'error', role: 'alert' }, e.status === 404 ? `There is no job ${id}.` : `Could not load the job: ${e.message}`));
    }
  }
  poll();
  return () => { stopped = true; clearTimeout(timer); };
}
