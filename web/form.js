// The submit form (/new): name, tags, base design (from /api/vehicles), rows of varied
// parameters (list, range by count, range by step), the design of experiments, overrides typed
// by the base design's fields, and priority. It posts the sweep, shows each API error next to
// the control its field path names (longest prefix), and goes to the new sweep on 201.

import { describe, getJson, write } from '/assets/api.js';
import { h, message, navigate, replace } from '/assets/dom.js';

const MODES = [['list', 'List of values'], ['count', 'Range by count'], ['step', 'Range by step']];
const DOES = [['full_factorial', 'Full factorial'], ['one_at_a_time', 'One at a time'], ['latin_hypercube', 'Latin hypercube']];
const EXAMPLE = { field: 'frequency_hz', mode: 'count', start: '9', stop: '14', count: '6' };

/** Renders the form into main. */
export function renderForm(main) {
  document.title = 'New sweep · flapsweep';
  const form = h('form', { id: 'new-sweep', class: 'sweep-form', novalidate: true, 'aria-labelledby': 'form-title' },
    message('muted', 'Loading the base designs…'));
  main.append(
    h('div', { class: 'page-head' }, h('h1', { id: 'form-title' }, 'New sweep')),
    h('p', { class: 'muted' }, 'Vary design parameters of a base vehicle; every combination becomes a design point.'),
    form);
  let stopped = false;
  getJson('/api/vehicles')
    .then(({ vehicles }) => stopped || build(form, vehicles))
    .catch((e) => stopped || replace(form, message('error', `The base designs could not be loaded: ${describe(e)}`)));
  return () => {
    stopped = true;
  };
}

/** The type of each design field of a vehicle ('number', 'boolean' or 'string'), name excluded. */
function fieldTypes(vehicle) {
  return Object.entries(vehicle.design).filter(([k]) => k !== 'name').map(([k, v]) => [k, typeof v]);
}

/** Why text is not a value of the type (number or boolean), or null. */
function typeProblem(text, type) {
  const t = text.trim();
  if (type === 'number' && (t === '' || !Number.isFinite(Number(t)))) return t ? `“${t}” is not a number.` : 'Enter a number.';
  if (type === 'boolean' && t !== 'true' && t !== 'false') return `“${t}” is not true or false.`;
  return null;
}

/** The first type problem of a comma-separated list, or null. */
function listProblem(text, type) {
  return text.split(',').filter((t) => t.trim()).map((t) => typeProblem(t, type)).find(Boolean) ?? null;
}

function parseValue(text, type) {
  const t = text.trim();
  if (type === 'number') {
    const n = Number(t);
    return t !== '' && Number.isFinite(n) ? n : t;
  }
  if (type === 'boolean' && (t === 'true' || t === 'false')) return t === 'true';
  return t;
}

const input = (id, attrs = {}) => h('input', { id, name: id, type: 'text', ...attrs });

function field(id, label, control, hint) {
  return h('div', { class: 'field' }, h('label', { for: id }, label), control,
    hint && h('p', { class: 'hint', id: `${id}-hint` }, hint));
}

function fieldSelect(id, types, chosen) {
  return h('select', { id, name: id, value: chosen }, types.map(([k]) => h('option', { value: k }, k)));
}

function build(form, vehicles) {
  const chosen = { vehicle: vehicles.find((v) => v.name === 'seed') ?? vehicles[0] };
  const types = () => fieldTypes(chosen.vehicle);
  const typeOf = (name) => typeof chosen.vehicle.design[name];
  const c = sweepControls(vehicles, chosen.vehicle.name);
  const vary = rowList('add-vary', 'Add parameter', (id, initial, remove) => varyRow(id, types(), typeOf, initial, remove));
  const overrides = rowList('add-override', 'Add override',
    (id, _, remove) => overrideRow(id, types(), (k) => chosen.vehicle.design[k], remove));
  const general = h('p', { id: 'form-error', class: 'field-error general', tabindex: '-1', hidden: true });
  const submit = h('button', { id: 'submit-sweep', type: 'submit', class: 'primary' }, 'Submit sweep');

  c.base.addEventListener('change', () => {
    chosen.vehicle = vehicles.find((v) => v.name === c.base.value);
    for (const row of [...vary.rows, ...overrides.rows]) row.setTypes(types());
  });
  c.doe.addEventListener('change', () => {
    c.lhs.hidden = c.doe.value !== 'latin_hypercube';
  });
  replace(form,
    h('fieldset', {}, h('legend', {}, 'Sweep'),
      h('div', { class: 'row' },
        field('sweep-name', 'Name', c.name),
        field('sweep-tags', 'Tags', c.tags, 'Comma-separated.'),
        field('sweep-base', 'Base design', c.base))),
    h('fieldset', {}, h('legend', {}, 'Varied parameters'),
      h('p', { class: 'hint' }, 'Lists take numbers separated by commas; vein_layout takes preset names, rigid_wing true or false.'),
      vary.el),
    h('fieldset', {}, h('legend', {}, 'Design of experiments'),
      h('div', { class: 'row' }, field('sweep-doe', 'Design', c.doe)),
      c.lhs),
    h('fieldset', {}, h('legend', {}, 'Overrides'),
      h('p', { class: 'hint' }, 'Design fields set on the base before varying, e.g. cheaper numerics.'),
      overrides.el),
    h('fieldset', {}, h('legend', {}, 'Queue'),
      h('div', { class: 'row' }, field('sweep-priority', 'Priority', c.priority, 'Higher runs first.'))),
    general,
    h('div', { class: 'actions' }, submit));
  vary.add(EXAMPLE);

  const rows = () => [...vary.rows, ...overrides.rows];
  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    clearErrors(form, general);
    const found = problemsOf(c, rows());
    if (found.length) {
      found.forEach(([control, problem]) => markInvalid(control, problem));
      found[0][0].focus();
      return;
    }
    submit.disabled = true;
    try {
      const sweep = await write('POST', '/api/sweeps', requestOf(c, vary.rows, overrides.rows));
      navigate(`/sweeps/${sweep.id}`);
    } catch (e) {
      showError(e, targetsOf(c, rows()), general);
    } finally {
      submit.disabled = false;
    }
  });
  form.addEventListener('input', (event) => clearError(event.target));
}

/** The form's single controls (name, tags, base, design of experiments, priority). */
function sweepControls(vehicles, chosen) {
  const samples = input('sweep-samples', { type: 'number', value: '20', inputmode: 'numeric' });
  const seed = input('sweep-seed', { type: 'number', inputmode: 'numeric', placeholder: 'random', 'aria-describedby': 'sweep-seed-hint' });
  return {
    name: input('sweep-name', { value: 'Frequency sweep', autocomplete: 'off' }),
    tags: input('sweep-tags', { placeholder: 'e.g. hover, nightly', 'aria-describedby': 'sweep-tags-hint' }),
    base: h('select', { id: 'sweep-base', name: 'sweep-base', value: chosen },
      vehicles.map((v) => h('option', { value: v.name }, v.source === 'embedded' ? v.name : `${v.name} (${v.source})`))),
    doe: h('select', { id: 'sweep-doe', name: 'sweep-doe' }, DOES.map(([v, t]) => h('option', { value: v }, t))),
    samples,
    seed,
    lhs: h('div', { class: 'row', hidden: true },
      field('sweep-samples', 'Samples', samples),
      field('sweep-seed', 'Seed', seed, 'Empty: the server picks one and stores it.')),
    priority: input('sweep-priority', { type: 'number', value: '0', inputmode: 'numeric', 'aria-describedby': 'sweep-priority-hint' }),
  };
}

/** A growing list of rows with its Add button: add(initial) appends one made by
 * make(id, initial, remove); removing a row puts focus back on the Add button. */
function rowList(buttonId, buttonText, make) {
  const rows = [];
  const list = h('div', { class: 'rows' });
  let next = 0;
  const add = (initial) => {
    const row = make(next++, initial, () => {
      rows.splice(rows.indexOf(row), 1);
      row.el.remove();
      button.focus();
    });
    rows.push(row);
    list.append(row.el);
    return row;
  };
  const button = h('button', { id: buttonId, type: 'button', onclick: () => add().focus() }, buttonText);
  return { el: [list, button], rows, add };
}

/** The POST /api/sweeps body the form describes. */
function requestOf(c, varyRows, overrideRows) {
  const lhs = c.doe.value === 'latin_hypercube';
  return {
    name: c.name.value.trim(),
    base: c.base.value,
    overrides: Object.fromEntries(overrideRows.map((r) => r.entry())),
    vary: Object.fromEntries(varyRows.map((r) => r.entry())),
    doe: c.doe.value,
    samples: lhs ? parseValue(c.samples.value, 'number') : undefined,
    seed: lhs && c.seed.value.trim() ? parseValue(c.seed.value, 'number') : undefined,
    tags: c.tags.value.split(',').map((t) => t.trim()).filter(Boolean),
    priority: parseValue(c.priority.value, 'number'),
  };
}

/** [control, problem] for every value that is not of its field's type (checked before posting). */
function problemsOf(c, rows) {
  const lhs = c.doe.value === 'latin_hypercube';
  return [
    [c.priority, typeProblem(c.priority.value, 'number')],
    [c.samples, lhs ? typeProblem(c.samples.value, 'number') : null],
    [c.seed, lhs && c.seed.value.trim() ? typeProblem(c.seed.value, 'number') : null],
    ...rows.flatMap((r) => r.problems()),
  ].filter(([, problem]) => problem);
}

/** [field path, control] for every control an API error can name. */
function targetsOf(c, rows) {
  return [
    ['name', c.name], ['tags', c.tags], ['base', c.base], ['doe', c.doe], ['samples', c.samples],
    ['seed', c.seed], ['priority', c.priority],
    ...rows.flatMap((r) => r.targets()),
  ];
}

/** One varied parameter: field, mode, and the inputs of that mode. */
function varyRow(id, types, typeOf, initial, onRemove) {
  const p = `vary-${id}`;
  const param = fieldSelect(`${p}-field`, types, initial?.field ?? types.find(([, t]) => t === 'number')?.[0]);
  const mode = h('select', { id: `${p}-mode`, name: `${p}-mode`, value: initial?.mode ?? 'list' },
    MODES.map(([v, t]) => h('option', { value: v }, t)));
  const inputs = Object.fromEntries(['list', 'start', 'stop', 'count', 'step'].map((k) => [k,
    input(`${p}-${k}`, { value: initial?.[k] ?? '', inputmode: k === 'list' ? null : 'decimal',
      placeholder: k === 'list' ? 'e.g. 10, 12, 14' : null })]));
  const boxes = {
    list: field(`${p}-list`, 'Values', inputs.list),
    start: field(`${p}-start`, 'Start', inputs.start),
    stop: field(`${p}-stop`, 'Stop', inputs.stop),
    count: field(`${p}-count`, 'Count', inputs.count),
    step: field(`${p}-step`, 'Step', inputs.step),
  };
  for (const k of ['start', 'stop', 'count', 'step']) boxes[k].classList.add('short');
  const remove = h('button', { type: 'button', class: 'remove', onclick: onRemove }, 'Remove');
  const used = { list: ['list'], count: ['start', 'stop', 'count'], step: ['start', 'stop', 'step'] };
  const refresh = () => {
    const numeric = typeOf(param.value) === 'number';
    if (!numeric) mode.value = 'list';
    mode.disabled = !numeric;
    for (const [k, box] of Object.entries(boxes)) box.hidden = !used[mode.value].includes(k);
    remove.setAttribute('aria-label', `Remove varied parameter ${param.value}`);
  };
  param.addEventListener('change', refresh);
  mode.addEventListener('change', refresh);

  const entry = () => {
    const type = typeOf(param.value);
    if (mode.value === 'list') {
      return [param.value, inputs.list.value.split(',').filter((t) => t.trim()).map((t) => parseValue(t, type))];
    }
    const levels = {};
    for (const k of used[mode.value]) levels[k] = parseValue(inputs[k].value, 'number');
    return [param.value, levels];
  };
  const problems = () => {
    const type = typeOf(param.value);
    if (mode.value === 'list') return [[inputs.list, listProblem(inputs.list.value, type)]];
    return used[mode.value].map((k) => [inputs[k], typeProblem(inputs[k].value, 'number')]);
  };
  const targets = () => [
    [`vary.${param.value}`, mode.value === 'list' ? inputs.list : param],
    ...used[mode.value].filter((k) => k !== 'list').map((k) => [`vary.${param.value}.${k}`, inputs[k]]),
  ];
  refresh();
  return {
    el: h('div', { class: 'param-row', role: 'group', 'aria-label': `Varied parameter ${id + 1}` },
      field(`${p}-field`, 'Parameter', param), field(`${p}-mode`, 'Levels', mode),
      Object.values(boxes), h('div', { class: 'field remove-box' }, remove)),
    entry,
    problems,
    targets,
    focus: () => param.focus(),
    setTypes: (next) => {
      keepOptions(param, next);
      refresh();
    },
  };
}

/** One override: a design field and its value, parsed by the base design's type. */
function overrideRow(id, types, baseValue, onRemove) {
  const p = `override-${id}`;
  const key = fieldSelect(`${p}-field`, types, types[0]?.[0]);
  const value = input(`${p}-value`);
  const remove = h('button', { type: 'button', class: 'remove', onclick: onRemove }, 'Remove');
  const fill = () => {
    value.value = String(baseValue(key.value));
    remove.setAttribute('aria-label', `Remove override ${key.value}`);
  };
  key.addEventListener('change', fill);
  fill();
  return {
    el: h('div', { class: 'param-row', role: 'group', 'aria-label': `Override ${id + 1}` },
      field(`${p}-field`, 'Field', key), field(`${p}-value`, 'Value', value),
      h('div', { class: 'field remove-box' }, remove)),
    entry: () => [key.value, parseValue(value.value, typeof baseValue(key.value))],
    problems: () => [[value, typeProblem(value.value, typeof baseValue(key.value))]],
    targets: () => [[`overrides.${key.value}`, value]],
    focus: () => key.focus(),
    setTypes: (next) => {
      keepOptions(key, next);
      fill();
    },
  };
}

/** Replaces a field select's options, keeping its choice when the new list has it. */
function keepOptions(select, types) {
  const keep = select.value;
  replace(select, types.map(([k]) => h('option', { value: k }, k)));
  if (types.some(([k]) => k === keep)) select.value = keep;
}

/** The control an error's field path names: the registered path that is its longest prefix. */
function targetOf(path, targets) {
  let best = null;
  for (const [prefix, control] of targets) {
    const matches = path === prefix || path.startsWith(`${prefix}.`) || path.startsWith(`${prefix}[`);
    if (matches && control.offsetParent !== null && (!best || prefix.length > best[0].length)) best = [prefix, control];
  }
  return best?.[1] ?? null;
}

function showError(error, targets, general) {
  const control = error.field ? targetOf(error.field, targets) : null;
  if (!control) {
    const inBody = error.field && (error.status === 400 || error.status === 422);
    general.textContent = inBody ? `${error.field}: ${describe(error)}` : describe(error);
    general.hidden = false;
    general.focus();
    return;
  }
  markInvalid(control, describe(error));
  control.focus();
}

/** Shows a message next to a control and ties it to it (aria-invalid, aria-describedby). */
function markInvalid(control, text) {
  const note = h('p', { class: 'field-error', id: `${control.id}-error` }, text);
  control.closest('.field').append(note);
  control.setAttribute('aria-invalid', 'true');
  setDescribedBy(control, note.id, true);
}

function clearError(control) {
  if (!control.hasAttribute?.('aria-invalid')) return;
  control.removeAttribute('aria-invalid');
  setDescribedBy(control, `${control.id}-error`, false);
  document.getElementById(`${control.id}-error`)?.remove();
}

function clearErrors(form, general) {
  for (const control of form.querySelectorAll('[aria-invalid]')) clearError(control);
  general.hidden = true;
  general.textContent = '';
}

function setDescribedBy(control, id, on) {
  const ids = (control.getAttribute('aria-describedby') ?? '').split(/\s+/).filter((x) => x && x !== id);
  if (on) ids.push(id);
  if (ids.length) control.setAttribute('aria-describedby', ids.join(' '));
  else control.removeAttribute('aria-describedby');
}
