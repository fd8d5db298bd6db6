// The dashboard's entry point: a hash router over the views. Each view renders into <main>
// and returns a function that stops its polling when the view is left.

import { h, replace } from './dom.js';
import { jobsView } from './jobs.js';
import { newJobView } from './newjob.js';
import { detailView } from './detail.js';
import { studiesView } from './studies.js';
import { compareView } from './compare.js';
import { fieldPlanView } from './field.js';

const main = document.getElementById('main');
let leave = null;

/** The view of a location hash: `#/jobs`, `#/new`, `#/jobs/{id}`, `#/studies`, `#/compare`, `#/field`. */
function route(hash) {
  const path = hash.replace(/^#/, '') || '/jobs';
  const parts = path.split('/').filter(Boolean);
  if (parts[0] === 'jobs' && parts[1]) return { name: 'jobs', run: (el) => detailView(el, decodeURIComponent(parts[1])) };
  switch (parts[0]) {
    case 'new': return { name: 'new', run: (el) => newJobView(el) };
    case 'studies': return { name: 'studies', run: (el) => studiesView(el) };
    case 'compare': return { name: 'compare', run: (el) => compareView(el) };
    case 'field': return { name: 'field', run: (el) => fieldPlanView(el) };
    default: return { name: 'jobs', run: (el) => jobsView(el) };
  }
}

async function show() {
  if (leave) leave();
  leave = null;
  const r = route(location.hash);
  for (const a of document.querySelectorAll('nav a[data-view]')) {
    if (a.dataset.view === r.name) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  }
  replace(main);
  try {
    leave = (await r.run(main)) || null;
  } catch (e) {
    replace(main, h('h1', {}, 'Something went wrong'), h('p', { class: 'error' }, String(e.message || e)));
  }
  // Move focus to the new content for keyboard and screen-reader users (not on first load).
  if (show.before) main.focus({ preventScroll: false });
  show.before = true;
}

window.addEventListener('hashchange', show);
show();
