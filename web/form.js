// The submit form (/new): name, tags, base design (from /api/vehicles), rows of varied
// parameters (list, range by count, range by step), the design of experiments, overrides typed
// by the base design's fields, and priority. It posts the sweep, shows each API error next to
// the control its field path names (longest prefix), and goes to the new sweep on 201.

import { describe, getJson, write } from '/assets/api.js';
import { DOE_LABELS, field, h, message, navigate, replace } from '/assets/dom.js';

const MODES = [['list', 'List of values'], ['count', 'Range by count'], ['step', 'Range by step']];
const EXAMPLE = { field: 'frequency_hz', mode: 'count', start: '9', stop: '14', count: '6' };

/** Renders the form into main; nothing happens after signal aborts (the user left). */
export async function renderForm(main, signal) {
  document.title = 'New sweep · flapsweep';
  const form = h('form', { id: 'new-sweep', class: 'sweep-form', novalidate: true, 'aria-labelledby': 'form-title' },
    message('muted', 'Loading the base designs…'));
  main.append(
    h('div', { class: 'page-head' }, h('h1', { id: 'form-title' }, 'New sweep')),
    h('p', { class: 'muted' }, 'Vary design parameters of a base vehicle; every combination becomes a design point.'),
    form);
  let vehicles;
  try {
    ({ vehicles } = await getJson('/api/vehicles', { signal }));
  } catch (e) {
    if (!signal.aborted) replace(form, message('error', `The base designs could not be loaded: ${describe(e)}`));
    return;
  }
  if (!signal.aborted) build(form, vehicles, signal);
}

/** A design value's type; an unset optional field (null, e.g. wing_area_mm2) holds a number when set. */
function valueType(v) {
  return v === null ? 'number' : typeof v;
}

/** The type of each design field of a vehicle ('number', 'boolean' or 'string'), name excluded. */
function fieldTypes(vehicle) {
  return Object.entries(vehicle.design).filter(([k]) => k !== 'name').map(([k, v]) => [k, valueType(v)]);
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

function fieldSelect(id, types, chosen) {
  return h('select', { id, name: id, value: chosen }, types.map(([k]) => h('option', { value: k }, k)));
}

function build(form, vehicles, signal) {
  const chosen = { vehicle: vehicles.find((v) => v.name === 'seed') ?? vehicles[0] };
  const types = () => fieldTypes(chosen.vehicle);
  const typeOf = (name) => valueType(chosen.vehicle.design[name]);
  const controls = sweepControls(vehicles, chosen.vehicle.name);
  const vary = rowList('add-vary', 'Add parameter', 'Varied parameter',
    (id, initial, remove) => varyRow(id, types(), typeOf, initial, remove));
  const overrides = rowList('add-override', 'Add override', 'Override',
    (id, _, remove) => overrideRow(id, types(), (k) => chosen.vehicle.design[k], remove));
  const general = h('p', { id: 'form-error', class: 'field-error general', tabindex: '-1', hidden: true });
  const submit = h('button', { id: 'submit-sweep', type: 'submit', class: 'primary' }, 'Submit sweep');

  controls.base.addEventListener('change', () => {
    chosen.vehicle = vehicles.find((v) => v.name === controls.base.value);
    for (const row of [...vary.rows, ...overrides.rows]) row.setTypes(types());
  });
  controls.doe.addEventListener('change', () => {
    controls.lhs.hidden = controls.doe.value !== 'latin_hypercube';
  });
  replace(form, ...formLayout(controls, vary, overrides), general, h('div', { class: 'actions' }, submit));
  vary.add(EXAMPLE);

  const rows = () => [...vary.rows, ...overrides.rows];
  form.addEventListener('submit', async (event) => {
    event.preventDefault();
    clearErrors(form, general);
    const found = problemsOf(controls, rows());
    if (found.length) {
      found.forEach(([control, problem]) => markInvalid(control, problem));
      found[0][0].focus();
      return;
    }
    const body = requestOf(controls, vary.rows, overrides.rows);
    submit.disabled = true;
    try {
      const sweep = await write('POST', '/api/sweeps', body);
      if (!signal.aborted) navigate(`/sweeps/${sweep.id}`);
    } catch (e) {
      if (!signal.aborted) showError(e, targetsOf(controls, rows()), general);
    } finally {
      submit.disabled = false;
    }
  });
  form.addEventListener('input', (event) => clearError(event.target));
}

/** The form's fieldsets, in order. */
function formLayout(controls, vary, overrides) {
  return [
    h('fieldset', {}, h('legend', {}, 'Sweep'),
      h('div', { class: 'row' },
        field('sweep-name', 'Name', controls.name),
        field('sweep-tags', 'Tags', controls.tags, 'Comma-separated.'),
        field('sweep-base', 'Base design', controls.base))),
    h('fieldset', {}, h('legend', {}, 'Varied parameters'),
      h('p', { class: 'hint' }, 'Lists take numbers separated by commas; vein_layout takes preset names, section_model thin or fe, rigid_wing true or false.'),
      vary.el),
    h('fieldset', {}, h('legend', {}, 'Design of experiments'),
      h('div', { class: 'row' }, field('sweep-doe', 'Design', controls.doe)),
      controls.lhs),
    h('fieldset', {}, h('legend', {}, 'Overrides'),
      h('p', { class: 'hint' }, 'Design fields set on the base before varying, e.g. cheaper numerics.'),
      overrides.el),
    h('fieldset', {}, h('legend', {}, 'Queue'),
      h('div', { class: 'row' }, field('sweep-priority', 'Priority', controls.priority, 'Higher runs first.'))),
  ];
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
    doe: h('select', { id: 'sweep-doe', name: 'sweep-doe' },
      Object.entries(DOE_LABELS).map(([v, t]) => h('option', { value: v }, t))),
    samples,
    seed,
    lhs: h('div', { class: 'row', hidden: true },
      field('sweep-samples', 'Samples', samples),
      field('sweep-seed', 'Seed', seed, 'Empty: the server picks one and stores it.')),
    priority: input('sweep-priority', { type: 'number', value: '0', inputmode: 'numeric', 'aria-describedby': 'sweep-priority-hint' }),
  };
}

/** A growing list of rows with its Add button: add(initial) appends one made by
 * make(id, initial, remove); removing a row puts focus back on the Add button. Ids come from a
 * counter (they must stay unique), but each row's group name says its position, which is what
 * a screen reader user hears. */
function rowList(buttonId, buttonText, groupName, make) {
  const rows = [];
  const list = h('div', { class: 'rows' });
  let next = 0;
  const renumber = () => rows.forEach((row, i) => row.el.setAttribute('aria-label', `${groupName} ${i + 1}`));
  const add = (initial) => {
    const row = make(next++, initial, () => {
      rows.splice(rows.indexOf(row), 1);
      row.el.remove();
      renumber();
      button.focus();
    });
    rows.push(row);
    list.append(row.el);
    renumber();
    return row;
  };
  const button = h('button', { id: buttonId, type: 'button', onclick: () => add().focus() }, buttonText);
  return { el: [list, button], rows, add };
}

/** The POST /api/sweeps body the form describes. */
function requestOf(controls, varyRows, overrideRows) {
  const lhs = controls.doe.value === 'latin_hypercube';
  return {
    name: controls.name.value.trim(),
    base: controls.base.value,
    overrides: Object.fromEntries(overrideRows.map((r) => r.entry())),
    vary: Object.fromEntries(varyRows.map((r) => r.entry())),
    doe: controls.doe.value,
    samples: lhs ? parseValue(controls.samples.value, 'number') : undefined,
    seed: lhs && controls.seed.value.trim() ? parseValue(controls.seed.value, 'number') : undefined,
    tags: controls.tags.value.split(',').map((t) => t.trim()).filter(Boolean),
    priority: parseValue(controls.priority.value, 'number'),
  };
}

/** [control, problem] for every value that is not of its field's type (checked before posting). */
function problemsOf(controls, rows) {
  const lhs = controls.doe.value === 'latin_hypercube';
  return [
    [controls.priority, typeProblem(controls.priority.value, 'number')],
    [controls.samples, lhs ? typeProblem(controls.samples.value, 'number') : null],
    [controls.seed, lhs && controls.seed.value.trim() ? typeProblem(controls.seed.value, 'number') : null],
    ...rows.flatMap((r) => r.problems()),
  ].filter(([, problem]) => problem);
}

/** [field path, control] for every control an API error can name. */
function targetsOf(controls, rows) {
  return [
    ['name', controls.name], ['tags', controls.tags], ['base', controls.base], ['doe', controls.doe], ['samples', controls.samples],
    ['seed', controls.seed], ['priority', controls.priority],
    ...rows.flatMap((r) => r.targets()),
  ];
}

/** The inputs of each mode of levels. */
const USED = { list: ['list'], count: ['start', 'stop', 'count'], step: ['start', 'stop', 'step'] };
const LEVEL_LABELS = { list: 'Values', start: 'Start', stop: 'Stop', count: 'Count', step: 'Step' };

/** One varied parameter: field, mode, and the inputs of that mode. */
function varyRow(id, types, typeOf, initial, onRemove) {
  const p = `vary-${id}`;
  const param = fieldSelect(`${p}-field`, types, initial?.field ?? types.find(([, t]) => t === 'number')?.[0]);
  const mode = h('select', { id: `${p}-mode`, name: `${p}-mode`, value: initial?.mode ?? 'list' },
    MODES.map(([v, t]) => h('option', { value: v }, t)));
  const { inputs, boxes } = levelInputs(p, initial);
  const remove = h('button', { type: 'button', class: 'remove', onclick: onRemove }, 'Remove');
  const refresh = () => {
    const numeric = typeOf(param.value) === 'number';
    if (!numeric) mode.value = 'list';
    mode.disabled = !numeric;
    for (const [k, box] of Object.entries(boxes)) box.hidden = !USED[mode.value].includes(k);
    remove.setAttribute('aria-label', `Remove varied parameter ${param.value}`);
  };
  param.addEventListener('change', refresh);
  mode.addEventListener('change', refresh);
  refresh();
  return {
    el: h('div', { class: 'param-row', role: 'group' },
      field(`${p}-field`, 'Parameter', param), field(`${p}-mode`, 'Levels', mode),
      Object.values(boxes), h('div', { class: 'field remove-box' }, remove)),
    entry: () => [param.value, levelsOf(mode.value, inputs, typeOf(param.value))],
    problems: () => levelProblems(mode.value, inputs, typeOf(param.value)),
    targets: () => [
      [`vary.${param.value}`, mode.value === 'list' ? inputs.list : param],
      ...USED[mode.value].filter((k) => k !== 'list').map((k) => [`vary.${param.value}.${k}`, inputs[k]]),
    ],
    focus: () => param.focus(),
    setTypes: (next) => {
      keepOptions(param, next);
      refresh();
    },
  };
}

/** A varied-parameter row's level inputs, each in its labelled box (ids `${p}-list` etc.). */
function levelInputs(p, initial) {
  const inputs = {};
  const boxes = {};
  for (const [k, label] of Object.entries(LEVEL_LABELS)) {
    inputs[k] = input(`${p}-${k}`, { value: initial?.[k] ?? '', inputmode: k === 'list' ? null : 'decimal',
      placeholder: k === 'list' ? 'e.g. 10, 12, 14' : null });
    boxes[k] = field(`${p}-${k}`, label, inputs[k]);
    if (k !== 'list') boxes[k].classList.add('short');
  }
  return { inputs, boxes };
}

/** The levels the inputs of a mode give: a list of values of the field's type, or a range. */
function levelsOf(mode, inputs, type) {
  if (mode === 'list') return inputs.list.value.split(',').filter((t) => t.trim()).map((t) => parseValue(t, type));
  return Object.fromEntries(USED[mode].map((k) => [k, parseValue(inputs[k].value, 'number')]));
}

/** [input, problem] for each input of a mode (problem null when its value is fine). */
function levelProblems(mode, inputs, type) {
  if (mode === 'list') return [[inputs.list, listProblem(inputs.list.value, type)]];
  return USED[mode].map((k) => [inputs[k], typeProblem(inputs[k].value, 'number')]);
}

/** One override: a design field and its value, parsed by the base design's type. */
function overrideRow(id, types, baseValue, onRemove) {
  const p = `override-${id}`;
  const key = fieldSelect(`${p}-field`, types, types[0]?.[0]);
  const value = input(`${p}-value`);
  const remove = h('button', { type: 'button', class: 'remove', onclick: onRemove }, 'Remove');
  const fill = () => {
    value.value = baseValue(key.value) === null ? '' : String(baseValue(key.value));
    remove.setAttribute('aria-label', `Remove override ${key.value}`);
  };
  key.addEventListener('change', fill);
  fill();
  return {
    el: h('div', { class: 'param-row', role: 'group' },
      field(`${p}-field`, 'Field', key), field(`${p}-value`, 'Value', value),
      h('div', { class: 'field remove-box' }, remove)),
    entry: () => [key.value, parseValue(value.value, valueType(baseValue(key.value)))],
    problems: () => [[value, typeProblem(value.value, valueType(baseValue(key.value)))]],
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
