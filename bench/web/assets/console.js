// The technician's console: one event stream per bench shown, the API for the rest
// (docs/web-console.md). No framework: the page is small, and it must work offline.
'use strict';

const state = {
  benches: [], bench: 0, role: 'none', source: null, status: {}, queue: [], trials: null,
  charts: {}, view: 'bench',
};

const $ = (id) => document.getElementById(id);
const text = (id, value) => { $(id).textContent = value === undefined || value === null ? '-' : String(value); };
const fixed = (v, d) => (typeof v === 'number' ? v.toFixed(d) : '-');
const hhmm = (ms) => new Date(ms).toLocaleTimeString([], { hour: '2-digit', minute: '2-digit', hourCycle: 'h23' });
const hhmmss = (ms) => new Date(ms).toLocaleTimeString([], { hour: '2-digit', minute: '2-digit', second: '2-digit', hourCycle: 'h23' });

// "2026-12-25T00:40:21.742Z" as "2026-12-25 00:40:21" (the columns say UTC).
const utc = (t) => String(t || '').replace('T', ' ').replace(/\.\d+Z$/, '').replace(/Z$/, '');

function duration(s) {
  if (typeof s !== 'number' || !isFinite(s)) return '--';
  s = Math.round(s);
  if (s >= 3600) return `${Math.floor(s / 3600)} h ${Math.floor((s % 3600) / 60)} min`;
  if (s >= 60) return `${Math.floor(s / 60)} min ${s % 60} s`;
  return `${s} s`;
}

// A line about what the operator just did; it goes after 10 s (a fault stays until the next).
function showMessage(message, kind) {
  const m = $('message');
  m.textContent = message;
  m.className = `banner ${kind || 'info'}`;
  m.hidden = !message;
  clearTimeout(state.messageTimer);
  if (kind !== 'fault') state.messageTimer = setTimeout(() => { m.hidden = true; }, 10000);
}

// Every call of the API: GET for reading, POST with the header that marks it as the console's
// own (a cross-site form cannot send it) for control.
async function api(path, body) {
  const options = body === undefined ? {} : {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', 'X-Bench-Console': '1' },
    body: JSON.stringify(body),
  };
  const response = await fetch(path, options);
  let reply;
  try { reply = await response.json(); } catch (e) { reply = { ok: false, error: `HTTP ${response.status}` }; }
  if (!response.ok || reply.ok === false) throw new Error(reply.error || `HTTP ${response.status}`);
  return reply;
}

function confirmAction(message) {
  return new Promise((resolve) => {
    const dialog = $('confirm');
    text('confirm-text', message);
    dialog.onclose = () => resolve(dialog.returnValue === 'yes');
    dialog.returnValue = '';
    dialog.showModal();
  });
}

async function control(call, question, body) {
  if (question && !(await confirmAction(question))) return;
  try {
    await api(`/api/${call}?bench=${state.bench}`, body || {});
    showMessage(`${call} requested`, 'info');
  } catch (e) {
    showMessage(`${call}: ${e.message}`, 'fault');
  }
}

// ---- views ----

function showView() {
  state.view = (location.hash || '#bench').slice(1);
  for (const v of ['bench', 'plots', 'queue', 'history']) $(`view-${v}`).hidden = v !== state.view;
  for (const a of document.querySelectorAll('nav a')) a.classList.toggle('active', a.dataset.view === state.view);
  if (state.view === 'queue') loadCampaigns();
  if (state.view === 'history') renderHistory();
}

function renderStatus(u) {
  const banner = $('banner-unreachable');
  banner.hidden = u.reachable;
  if (!u.reachable) {
    banner.textContent = `bench ${u.bench} unreachable since ${hhmm(u.unreachable_since_ms)}: ${u.unreachable_why}`;
  }
  const s = u.status || {};
  state.status = s;
  const st = s.state || (u.reachable ? 'idle' : 'unreachable');
  const badge = $('state');
  badge.textContent = u.reachable ? st : `${st} (unreachable)`;
  badge.className = `state state-${u.reachable ? st : 'unreachable'}`;
  text('campaign-name', s.campaign ? `${s.campaign} (campaign ${s.campaign_id})` : (s.message || ''));
  const sus = $('suspension');
  const held = st === 'suspended' || st === 'paused';
  sus.hidden = !held && st !== 'stopped';
  if (held) {
    const since = s.suspension && s.suspension.since_utc ? ` since ${hhmm(Date.parse(s.suspension.since_utc))}` : '';
    sus.textContent = `${st}${since}: ${(s.suspension && s.suspension.cause) || ''}`;
  } else if (st === 'stopped') {
    sus.textContent = `the queue stopped: ${s.queue_stopped}`;
  }
  const step = s.step || {};
  text('step', step.number ? `${step.number} of ${step.count}: ${step.name} (${step.kind})` : '-');
  const trial = s.trial || {};
  text('trial', trial.count ? `${trial.number} of ${trial.count}` : '-');
  const p = s.progress || {};
  $('progress-bar').style.width = `${Math.round(100 * (p.fraction || 0))}%`;
  text('units', p.units_total ? `${p.units_done} of ${p.units_total} trials and records` : '-');
  text('eta', duration(p.eta_s));
  const d = s.devices || {};
  const t = d.turntable || {};
  text('turntable-state', t.state);
  const rows = (t.angles_deg || []).map((a, i) =>
    `<tr><td>${['outer', 'middle', 'inner'][i]}</td><td>${fixed(a, 3)}&deg;</td><td>${escapeHtml(t.modes[i])}${t.moving[i] ? ', moving' : ''}</td></tr>`);
  $('axes').innerHTML = rows.join('');
  const c = d.chamber || {};
  text('chamber-state', c.state);
  text('chamber-air', fixed(c.air_c, 2));
  text('chamber-set', fixed(c.set_point_c, 1));
  const imu = s.imu || {};
  text('imu-power', imu.powered === undefined ? '' : imu.powered ? 'on' : 'off');
  text('imu-temp', fixed(imu.temp_c, 2));
  text('imu-rate', fixed(imu.frame_rate_hz, 0));
  text('imu-lost', imu.lost_samples);
  text('imu-crc', imu.crc_errors);
  text('imu-malformed', imu.malformed_frames);
  const operator = state.role === 'operator';
  $('btn-pause').disabled = !operator || st !== 'running';
  $('btn-resume').disabled = !operator || st !== 'paused';
  $('btn-abort').disabled = !operator || !['running', 'paused', 'suspended'].includes(st);
}

function renderQueue() {
  const rows = state.queue.filter((e) => e.state !== 'finished').map((e) => {
    const cancel = e.state === 'queued' && state.role === 'operator'
      ? `<button class="cancel" data-entry="${e.queue_id}">Cancel</button>` : '';
    return `<tr data-entry="${e.queue_id}"><td>${e.queue_id}</td><td>${escapeHtml(e.campaign)}</td><td>${e.state}</td><td>${utc(e.submitted_utc)}</td><td>${cancel}</td></tr>`;
  });
  $('queue-table').innerHTML = rows.join('') || '<tr><td colspan="5">nothing queued</td></tr>';
  for (const b of document.querySelectorAll('button.cancel')) {
    b.onclick = () => control('cancel', `Take entry ${b.dataset.entry} out of the queue?`, { queue_id: Number(b.dataset.entry) });
  }
}

function escapeHtml(s) {
  return String(s === undefined || s === null ? '' : s).replace(/[&<>"']/g, (ch) => `&#${ch.charCodeAt(0)};`);
}

function renderHistory() {
  const rows = state.queue.slice().reverse().map((e) => {
    const outcome = e.outcome || (e.message ? e.message : e.state);
    const link = e.campaign_id ? `<button class="details" data-campaign="${e.campaign_id}">Details</button>` : '';
    const durations = e.campaign_id ? `${duration(e.bench_duration_s)} / ${duration(e.wall_duration_s)}` : '-';
    return `<tr><td>${e.campaign_id || '-'}</td><td>${escapeHtml(e.campaign)}</td><td class="outcome-${escapeHtml(e.outcome || e.state)}">${escapeHtml(outcome)}</td><td>${durations}</td><td>${utc(e.submitted_utc)}</td><td>${link}</td></tr>`;
  });
  $('history-table').innerHTML = rows.join('') || '<tr><td colspan="6">no campaign yet</td></tr>';
  for (const b of document.querySelectorAll('button.details')) b.onclick = () => showCampaign(Number(b.dataset.campaign));
}

async function showCampaign(id) {
  const box = $('history-detail');
  box.hidden = false;
  box.textContent = 'reading...';
  try {
    const r = await api(`/api/results?bench=${state.bench}&campaign_id=${id}`);
    const events = r.events.map((e) => `<tr><td>${escapeHtml(utc(e.wall_utc))}</td><td>${escapeHtml(e.kind)}</td><td>${escapeHtml(e.message)}</td></tr>`);
    const report = r.report
      ? `<a class="report-link" href="${escapeHtml(r.report)}" target="_blank" rel="noopener">report</a>`
      : 'no report yet';
    box.innerHTML = `<h2>${escapeHtml(r.campaign)} (campaign ${id}): ${escapeHtml(r.state)}</h2>
      <p>${escapeHtml(r.message)}</p>
      <p>${duration(r.bench_duration_s)} on the bench in ${duration(r.wall_duration_s)};
      ${r.trials.length} trials; ${report}</p>
      <table><thead><tr><th>when (UTC)</th><th>event</th><th>message</th></tr></thead><tbody>${events.join('')}</tbody></table>`;
  } catch (e) {
    box.textContent = e.message;
  }
}

async function loadCampaigns() {
  try {
    const r = await api(`/api/campaigns?bench=${state.bench}`);
    text('campaign-folder', r.folder);
    const select = $('campaign-file');
    const chosen = select.value;
    select.innerHTML = r.files.map((f) => `<option>${escapeHtml(f)}</option>`).join('');
    if (r.files.includes(chosen)) select.value = chosen;
  } catch (e) {
    showMessage(e.message, 'fault');
  }
  renderQueue();
}

async function showPlan() {
  const file = $('campaign-file').value;
  const box = $('plan');
  box.hidden = false;
  $('btn-submit').hidden = true;
  box.textContent = 'validating...';
  try {
    const r = await api(`/api/plan?bench=${state.bench}`, { file });
    const steps = r.plan.steps.map((s) => `<tr><td>${s.index + 1}</td><td>${escapeHtml(s.name)}</td><td>${escapeHtml(s.kind)}</td><td>${s.units}</td><td>${duration(s.estimated_s)}</td></tr>`);
    box.innerHTML = `<p><strong>${escapeHtml(r.campaign)}</strong>: valid, ${r.plan.units} trials and records,
      about ${duration(r.plan.estimated_s)} on real hardware</p>
      <table><thead><tr><th>step</th><th>name</th><th>kind</th><th>units</th><th>duration</th></tr></thead><tbody>${steps.join('')}</tbody></table>`;
    $('btn-submit').hidden = false;
    $('btn-submit').dataset.file = file;
  } catch (e) {
    box.textContent = e.message;
  }
}

async function submit() {
  const file = $('btn-submit').dataset.file;
  if (!(await confirmAction(`Queue ${file} on bench ${state.benches[state.bench]}?`))) return;
  try {
    const r = await api(`/api/submit?bench=${state.bench}`, { file });
    showMessage(`queued ${r.campaign} as entry ${r.queue_id} (${r.ahead} ahead of it)`, 'info');
    $('btn-submit').hidden = true;
    $('plan').hidden = true;
  } catch (e) {
    showMessage(`submit: ${e.message}`, 'fault');
  }
}

// ---- plots ----

function lineChart(id, datasets, xTitle, yTitle, xType) {
  return new Chart($(id), {
    type: 'line',
    data: { datasets },
    options: {
      animation: false, responsive: true, maintainAspectRatio: false, parsing: false, normalized: true,
      elements: { point: { radius: 0 }, line: { borderWidth: 1.5 } },
      scales: {
        x: { type: 'linear', title: { display: true, text: xTitle },
          // Seconds too when the plot spans less than 10 minutes (a simulated night, or a start).
          ticks: xType === 'time' ? {
            callback: (v, i, ticks) => (ticks[ticks.length - 1].value - ticks[0].value < 600e3 ? hhmmss(v) : hhmm(v)),
          } : {} },
        y: { title: { display: true, text: yTitle } },
      },
    },
  });
}

function makeCharts() {
  if (typeof Chart === 'undefined') return;
  state.charts.temperatures = lineChart('plot-temperatures', [
    { label: 'chamber air', data: [], borderColor: '#1f77b4' },
    { label: 'set point', data: [], borderColor: '#999', borderDash: [4, 4] },
    { label: 'IMU', data: [], borderColor: '#d62728' },
  ], 'time', 'deg C', 'time');
  state.charts.window = lineChart('plot-window', [
    { label: 'x', data: [], borderColor: '#1f77b4' },
    { label: 'y', data: [], borderColor: '#2ca02c' },
    { label: 'z', data: [], borderColor: '#d62728' },
  ], 'bench time in the window [s]', 'mg');
  state.charts.headings = new Chart($('plot-headings'), {
    type: 'scatter', data: { datasets: [] },
    options: { animation: false, responsive: true, maintainAspectRatio: false,
      scales: { x: { title: { display: true, text: 'trial' } }, y: { title: { display: true, text: 'deg' } } } },
  });
}

function resetPlots() {
  for (const c of Object.values(state.charts)) {
    for (const d of c.data.datasets) d.data = [];
    c.update('none');
  }
  state.windowStart = undefined;
}

function addPoints(u) {
  const charts = state.charts;
  if (!charts.temperatures) return;
  if (u.temperatures) {
    const [air, set, imu] = charts.temperatures.data.datasets;
    for (const [t, a, s, i] of u.temperatures) {
      if (typeof a === 'number') air.data.push({ x: t, y: a });
      if (typeof s === 'number') set.data.push({ x: t, y: s });
      if (typeof i === 'number') imu.data.push({ x: t, y: i });
    }
    const oldest = Date.now() - 24 * 3600e3;
    for (const d of charts.temperatures.data.datasets) while (d.data.length && d.data[0].x < oldest) d.data.shift();
    charts.temperatures.update('none');
  }
  if (u.window_started !== undefined) {
    for (const d of charts.window.data.datasets) d.data = [];
    state.windowStart = undefined;
  }
  if (u.window_points) {
    for (const [t, e] of u.window_points) {
      if (state.windowStart === undefined) state.windowStart = t;
      e.forEach((v, i) => { if (typeof v === 'number') charts.window.data.datasets[i].data.push({ x: t - state.windowStart, y: v }); });
    }
    charts.window.update('none');
  }
  if (u.trials) {
    const bySeries = new Map();
    for (const t of u.trials.trials || []) {
      for (const e of t.errors) {
        if (typeof e.heading_error_deg !== 'number') continue;
        const key = `${t.step} / ${e.compensation}`;
        if (!bySeries.has(key)) bySeries.set(key, []);
        bySeries.get(key).push({ x: t.trial, y: e.heading_error_deg });
      }
    }
    const colours = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f'];
    charts.headings.data.datasets = [...bySeries.entries()].map(([label, data], i) =>
      ({ label, data, backgroundColor: colours[i % colours.length], borderColor: colours[i % colours.length] }));
    charts.headings.update('none');
  }
}

// ---- the stream ----

function connect() {
  if (state.source) state.source.close();
  resetPlots();
  const source = new EventSource(`/api/events?bench=${state.bench}`);
  state.source = source;
  source.addEventListener('update', (event) => {
    $('banner-console').hidden = true;
    const u = JSON.parse(event.data);
    renderStatus(u);
    if (u.queue) {
      state.queue = u.queue;
      renderQueue();
      if (state.view === 'history') renderHistory();
    }
    addPoints(u);
  });
  source.onerror = () => {
    // EventSource reconnects by itself; meanwhile the page says it is not live.
    const b = $('banner-console');
    b.textContent = 'the console lost its connection to bench web; reconnecting...';
    b.hidden = false;
  };
}

async function start() {
  // The sign-in link bench web prints at its first start carries the operator's token after '#'
  // (never sent to a server): signed in with it, the page forgets it.
  if (location.hash.startsWith('#token=')) {
    const token = decodeURIComponent(location.hash.slice('#token='.length));
    history.replaceState(null, '', location.pathname);
    try {
      await api('/api/login', { token });
    } catch (e) {
      text('login-error', e.message);
    }
  }
  let session;
  try {
    session = await api('/api/session');
  } catch (e) {
    showMessage(e.message, 'fault');
    return;
  }
  state.benches = session.benches;
  state.role = session.role;
  $('banner-insecure').hidden = !session.insecure_http;
  if (session.role === 'none') {
    $('login').hidden = false;
    document.querySelector('main').hidden = true;
    return;
  }
  $('login').hidden = true;
  document.querySelector('main').hidden = false;
  text('role', `signed in as ${session.role}`);
  document.body.classList.toggle('viewer', session.role !== 'operator');
  $('bench-select').innerHTML = state.benches.map((b, i) => `<option value="${i}">${escapeHtml(b)}</option>`).join('');
  $('bench-select').hidden = state.benches.length < 2;
  makeCharts();
  connect();
  showView();
}

window.addEventListener('DOMContentLoaded', () => {
  window.addEventListener('hashchange', showView);
  $('bench-select').onchange = () => { state.bench = Number($('bench-select').value); showMessage(''); connect(); showView(); };
  $('btn-pause').onclick = () => control('pause', 'Pause the campaign? The bench is made safe and the trial is repeated on resume.');
  $('btn-resume').onclick = () => control('resume', 'Resume the campaign? The interrupted trial is repeated.');
  $('btn-abort').onclick = () => control('abort', 'Abort the campaign? It ends aborted; what it committed stays.');
  $('btn-plan').onclick = showPlan;
  $('btn-submit').onclick = submit;
  $('login-form').onsubmit = async (event) => {
    event.preventDefault();
    try {
      await api('/api/login', { token: $('login-token').value });
      location.reload();
    } catch (e) {
      text('login-error', e.message);
    }
  };
  start();
});
