// Small DOM helpers: elements are built with text content, never from HTML strings, so no
// value from the API can inject markup.

/**
 * Creates an element. `attrs` sets attributes (`class`, `href`, `for`, …); an `on…` key adds an
 * event listener; `false`/`null`/`undefined` values are skipped. Children are nodes or strings
 * (strings become text nodes); arrays are flattened; `null`/`false` children are skipped.
 */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === false || value === null || value === undefined) continue;
    if (key.startsWith('on') && typeof value === 'function') {
      el.addEventListener(key.slice(2), value);
    } else if (value === true) {
      el.setAttribute(key, '');
    } else {
      el.setAttribute(key, String(value));
    }
  }
  append(el, children);
  return el;
}

/** Appends children (nodes, strings, arrays of them) to `el`. */
export function append(el, children) {
  for (const c of children.flat(Infinity)) {
    if (c === null || c === undefined || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

/** Replaces the children of `el`. */
export function replace(el, ...children) {
  el.replaceChildren();
  return append(el, children);
}

/** A number with `digits` decimals, or an en dash when it does not exist. */
export function num(value, digits = 1) {
  return typeof value === 'number' && Number.isFinite(value) ? value.toFixed(digits) : '–';
}

/** An ISO time as the browser's local date and time. */
export function time(iso) {
  if (!iso) return '–';
  const d = new Date(iso);
  return Number.isNaN(d.getTime()) ? iso : d.toLocaleString();
}

/** A snake_case identifier in words (`sandy_loam` → `sandy loam`). */
export function words(id) {
  return String(id ?? '').replaceAll('_', ' ');
}

/** A status badge. */
export function badge(status) {
  return h('span', { class: `badge status-${status}` }, status);
}

/** A table from a header row and body rows (arrays of cells: nodes or strings). */
export function table(caption, head, rows, attrs = {}) {
  return h('table', attrs,
    caption ? h('caption', {}, caption) : null,
    h('thead', {}, h('tr', {}, head.map((c) => h('th', { scope: 'col' }, c)))),
    h('tbody', {}, rows.map((r) => h('tr', {}, r.map((c, i) =>
      i === 0 ? h('th', { scope: 'row' }, c) : h('td', {}, c))))));
}
