// The sandslider viewer (docs/viewer.md): frames rendered by the server (/api/frame/N.png), picks,
// traces and live-run controls through its JSON API. No library, no network beyond this server.
'use strict';

const $ = (id) => document.getElementById(id);
const Q = new URLSearchParams(location.search);  // frame=, steps=, off=, on=, click=px,py, pick=ID, test=1
const S = {
  info: null, frames: 0, frame: 0, playing: false, speed: 1,
  layers: new Set(), forceScale: null, forceAuto: false, speedMax: '', cmap: '',
  follow: true, width: 60, dx: 0, box: null,  // mm; box = {x0, x1, y0, y1} when not following
  view: null, pickId: null, pick: null, signals: null,
  busy: false, pending: null, waiters: [], objectUrl: null,
};

const fmt = (v, p = 5) => (v === null || v === undefined || !isFinite(v)) ? '–' : Number(v).toPrecision(p);
const fexp = (v) => (v === null || v === undefined || !isFinite(v)) ? '–' : Number(v).toExponential(4);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function getJSON(url, init) {
  const r = await fetch(url, init);
  const j = await r.json().catch(() => ({ error: 'not JSON (HTTP ' + r.status + ')' }));
  if (!r.ok) throw new Error(j.error || ('HTTP ' + r.status));
  return j;
}
function status(msg, bad) {
  $('status').textContent = msg || '';
  $('status').className = bad ? 'bad' : 'muted';
}

// ---- URLs ---------------------------------------------------------------------------------------
function cameraParam() {
  if (S.follow || !S.box) return 'follow:' + +S.width.toFixed(4) + ',' + +S.dx.toFixed(4);
  const b = S.box;
  return 'fixed:' + [b.x0, b.x1, b.y0, b.y1].map((v) => +v.toFixed(4)).join(',');
}
function viewParams() {
  const p = new URLSearchParams();
  p.set('layers', [...S.layers].join(',') || 'grains');
  p.set('camera', cameraParam());
  p.set('size', S.info.width_px + 'x' + S.info.height_px);
  return p;
}
function frameUrl(k) {
  const p = viewParams();
  if (!S.forceAuto && S.forceScale > 0) p.set('force_scale', String(S.forceScale));
  if (S.speedMax !== '') p.set('speed_max', S.speedMax);
  if (S.cmap) p.set('cmap', S.cmap);
  return '/api/frame/' + k + '.png?' + p.toString();
}

// ---- showing a frame (one request at a time; the newest wish wins) -------------------------------
function show(k) {
  k = Math.max(0, Math.min(S.frames - 1, k | 0));
  return new Promise((resolve) => {
    S.pending = k;
    S.waiters.push(resolve);
    if (!S.busy) pump();
  });
}
// resolves once no frame is being loaded or waiting
function idle() {
  return S.busy ? new Promise((r) => S.waiters.push(() => setTimeout(() => idle().then(r), 0))) : Promise.resolve();
}
async function pump() {
  S.busy = true;
  while (S.pending !== null) {
    const k = S.pending;
    S.pending = null;
    const waiters = S.waiters.splice(0);
    try {
      await load(k);
    } catch (e) {
      status(String(e.message || e), true);
    }
    waiters.forEach((w) => w());
  }
  S.busy = false;
  S.waiters.splice(0).forEach((w) => w());
}
async function load(k) {
  if (S.frames === 0) return;
  const r = await fetch(frameUrl(k));
  if (!r.ok) {
    const j = await r.json().catch(() => ({}));
    throw new Error('frame ' + k + ': ' + (j.error || r.status));
  }
  const view = JSON.parse(r.headers.get('X-Sandslider-View'));
  const blob = await r.blob();
  const url = URL.createObjectURL(blob);
  await new Promise((res, rej) => { $('frame').onload = res; $('frame').onerror = rej; $('frame').src = url; });
  if (S.objectUrl) URL.revokeObjectURL(S.objectUrl);
  S.objectUrl = url;
  S.view = view;
  S.frame = k;
  // the force scale stays fixed across frames: the first frame's automatic one, unless set
  if (S.forceScale === null && view.force_scale_N_per_px > 0) {
    S.forceScale = +view.force_scale_N_per_px.toPrecision(4);
    $('force-scale').value = S.forceScale;
  }
  $('scrub').value = k;
  $('frame-label').textContent = 'frame ' + k + ' / ' + (S.frames - 1) + '  ·  x = ' + fmt(view.x_mm, 4) + ' mm  ·  t = ' + fmt(view.time_s, 4) + ' s';
  $('export-png').href = frameUrl(k) + '&download=1';
  if (S.pickId !== null) await pickById(S.pickId, false);
  else drawOverlay();
  drawTraces();
  status('');
}

// ---- pick -----------------------------------------------------------------------------------------
async function pickAt(x_mm, y_mm) {
  const j = await getJSON('/api/pick?frame=' + S.frame + '&x_mm=' + x_mm.toFixed(5) + '&y_mm=' + y_mm.toFixed(5));
  if (j.kind === 'grain') S.pickId = j.id;
  else S.pickId = null;
  S.pick = j;
  renderPick();
}
async function pickById(id, complain = true) {
  try {
    S.pick = await getJSON('/api/pick?frame=' + S.frame + '&id=' + id);
  } catch (e) {
    S.pick = { kind: 'gone', error: String(e.message || e), id };
    if (complain) status(S.pick.error, true);
  }
  S.pickId = id;
  renderPick();
}
function renderPick() {
  const p = S.pick, el = $('pick');
  drawOverlay();
  if (!p) { el.innerHTML = ''; return; }
  if (p.kind === 'none') {
    el.innerHTML = '<p>nothing here' + (p.nearest ? '; nearest: ' + p.nearest.body + ', ' + fmt(p.nearest.distance_mm, 3) + ' mm away' : '') + '</p>';
    return;
  }
  if (p.kind === 'gone') { el.innerHTML = '<p>grain ' + p.id + ' is not in this frame (it left the recorded window)</p>'; return; }
  const title = p.kind === 'grain' ? 'grain <span id="pick-id">' + p.id + '</span>' + (p.fixed ? ' (fixed)' : p.active ? '' : ' (frozen)')
                                   : 'slider disk <span id="pick-id">' + p.index + '</span>';
  let h = '<p class="pick-title">' + title + (p.stable_ids ? '' : ' <span class="bad" title="a recording made before grain ids were recorded">ids not stable</span>') + '</p>';
  h += '<table class="kv">';
  h += '<tr><th>x, y</th><td><span id="pick-x">' + fmt(p.x_mm, 6) + '</span>, <span id="pick-y">' + fmt(p.y_mm, 6) + '</span> mm</td></tr>';
  h += '<tr><th>v</th><td><span id="pick-vx">' + fmt(p.vx_mm_s, 5) + '</span>, <span id="pick-vy">' + fmt(p.vy_mm_s, 5) + '</span> mm/s</td></tr>';
  h += '<tr><th>ω</th><td><span id="pick-omega">' + fmt(p.omega_rad_s, 4) + '</span> rad/s</td></tr>';
  h += '<tr><th>d</th><td>' + fmt(p.d_mm, 4) + ' mm</td></tr></table>';
  h += '<table id="pick-contacts"><tr><th>with</th><th>F_n [N]</th><th>F_t [N]</th></tr>';
  for (const c of p.contacts) h += '<tr class="contact"><td>' + c.with + '</td><td class="fn">' + fexp(c.fn_N) + '</td><td class="ft">' + fexp(c.ft_N) + '</td></tr>';
  h += '</table>';
  h += '<p>' + p.contacts.length + ' contacts; ΣF = (<span id="pick-sx">' + fexp(p.sum_N[0]) + '</span>, <span id="pick-sy">' + fexp(p.sum_N[1]) + '</span>) N';
  if (p.weight_N) h += '<br>weight m g = <span id="pick-w">' + fexp(p.weight_N) + '</span> N; ΣF_y / m g = ' + fmt(p.sum_N[1] / p.weight_N, 4);
  h += '</p>';
  el.innerHTML = h;
}
function drawOverlay() {
  const svg = $('overlay'), v = S.view;
  if (!v) return;
  svg.setAttribute('viewBox', '0 0 ' + v.width_px + ' ' + v.height_px);
  let h = '';
  const p = S.pick;
  if (p && (p.kind === 'grain' || p.kind === 'slider_disk')) {
    const px = (p.x_mm - v.x0_mm) * v.px_per_mm, py = v.height_px - (p.y_mm - v.y0_mm) * v.px_per_mm;
    const r = Math.max(4, 0.5 * p.d_mm * v.px_per_mm + 3);
    h = '<circle cx="' + px + '" cy="' + py + '" r="' + r + '" class="ring"/>';
  }
  svg.innerHTML = h;
}
// image pixel of a mouse event -> world mm (the frame's own view)
function eventToWorld(ev) {
  const img = $('frame'), rect = img.getBoundingClientRect(), v = S.view;
  const px = (ev.clientX - rect.left) * v.width_px / rect.width, py = (ev.clientY - rect.top) * v.height_px / rect.height;
  return { x: v.x0_mm + px / v.px_per_mm, y: v.y0_mm + (v.height_px - py) / v.px_per_mm };
}

// ---- camera: drag to pan, wheel to zoom --------------------------------------------------------------
function toFixedBox() {
  const v = S.view;
  S.box = { x0: v.x0_mm, x1: v.x0_mm + v.width_px / v.px_per_mm, y0: v.y0_mm, y1: v.y0_mm + v.height_px / v.px_per_mm };
}
function setupCamera() {
  const img = $('frame');
  let drag = null;
  img.addEventListener('mousedown', (ev) => { drag = { x: ev.clientX, y: ev.clientY, moved: false }; ev.preventDefault(); });
  window.addEventListener('mouseup', async (ev) => {
    if (!drag) return;
    const d = drag;
    drag = null;
    if (!d.moved) { if (S.view) await pickAt(eventToWorld(ev).x, eventToWorld(ev).y).catch((e) => status(e.message, true)); return; }
    const rect = img.getBoundingClientRect(), mmPerCss = (S.view.width_px / rect.width) / S.view.px_per_mm;
    const dx = (ev.clientX - d.x) * mmPerCss, dy = (ev.clientY - d.y) * mmPerCss;
    if (S.follow) S.dx -= dx;
    else { S.box.x0 -= dx; S.box.x1 -= dx; S.box.y0 += dy; S.box.y1 += dy; }
    show(S.frame);
  });
  window.addEventListener('mousemove', (ev) => { if (drag && Math.hypot(ev.clientX - drag.x, ev.clientY - drag.y) > 3) drag.moved = true; });
  img.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    if (!S.view) return;
    const f = ev.deltaY > 0 ? 1.25 : 0.8;
    if (S.follow) {
      S.width = Math.min(2000, Math.max(0.5, S.width * f));
      $('cam-width').value = +S.width.toFixed(3);
    } else {
      const w = eventToWorld(ev), b = S.box;
      S.box = { x0: w.x + (b.x0 - w.x) * f, x1: w.x + (b.x1 - w.x) * f, y0: w.y + (b.y0 - w.y) * f, y1: w.y + (b.y1 - w.y) * f };
    }
    show(S.frame);
  }, { passive: false });
  $('follow').onchange = () => {
    S.follow = $('follow').checked;
    if (!S.follow && S.view) toFixedBox();
    show(S.frame);
  };
  $('cam-width').onchange = () => {
    const w = parseFloat($('cam-width').value);
    if (w > 0) { S.width = w; S.follow = true; $('follow').checked = true; show(S.frame); }
  };
  $('cam-reset').onclick = () => {
    S.width = S.info.view_width_mm; S.dx = 0; S.follow = true; S.box = null;
    $('follow').checked = true; $('cam-width').value = S.width; show(S.frame);
  };
}

// ---- traces: y − y0, θ, h − h0, S_h against x ------------------------------------------------------
const PANELS = [['y_minus_y0_mm', 'y − y0 [mm]'], ['theta_deg', 'θ [deg]'], ['h_minus_h0_mm', 'h − h0 [mm]'], ['heap', 'S_h']];
async function refreshSignals() {
  const have = S.signals ? S.signals.x_mm.length : 0;
  const j = await getJSON('/api/signals?from=' + have);
  if (!S.signals || j.from === 0) S.signals = j;
  else for (const k of ['x_mm', 'y_minus_y0_mm', 'theta_deg', 'h_minus_h0_mm', 'heap']) S.signals[k].push(...j[k]);
  drawTraces();
}
function traceGeometry() {
  const c = $('traces'), s = S.signals, n = s ? s.x_mm.length : 0;
  let x0 = Infinity, x1 = -Infinity;
  for (let i = 0; i < n; ++i) if (isFinite(s.x_mm[i])) { x0 = Math.min(x0, s.x_mm[i]); x1 = Math.max(x1, s.x_mm[i]); }
  if (!(x1 > x0)) { x0 = 0; x1 = Math.max(1, x0 + 1); }
  const L = 70, R = 10, ph = c.height / PANELS.length;
  return { c, s, n, x0, x1, L, R, ph, X: (x) => L + (x - x0) / (x1 - x0) * (c.width - L - R) };
}
function drawTraces() {
  const g = traceGeometry(), ctx = g.c.getContext('2d');
  ctx.clearRect(0, 0, g.c.width, g.c.height);
  ctx.font = '11px sans-serif';
  PANELS.forEach(([key, label], p) => {
    const top = p * g.ph + 4, h = g.ph - 16;
    ctx.fillStyle = '#333';
    ctx.fillText(label, 4, top + h / 2 + 4);
    ctx.strokeStyle = '#ccc';
    ctx.strokeRect(g.L, top, g.c.width - g.L - g.R, h);
    if (!g.s || g.n === 0) return;
    const v = g.s[key];
    let lo = Infinity, hi = -Infinity;
    for (const y of v) if (isFinite(y)) { lo = Math.min(lo, y); hi = Math.max(hi, y); }
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    const Y = (y) => top + h - (y - lo) / (hi - lo) * h;
    ctx.fillStyle = '#888';
    ctx.fillText(fmt(hi, 3), g.L - 40, top + 9);
    ctx.fillText(fmt(lo, 3), g.L - 40, top + h);
    ctx.strokeStyle = '#1f5fa8';
    ctx.beginPath();
    let started = false;
    for (let i = 0; i < g.n; ++i) {
      if (!isFinite(v[i]) || !isFinite(g.s.x_mm[i])) { started = false; continue; }
      if (started) ctx.lineTo(g.X(g.s.x_mm[i]), Y(v[i])); else ctx.moveTo(g.X(g.s.x_mm[i]), Y(v[i]));
      started = true;
    }
    ctx.stroke();
    if (S.frame < g.n && isFinite(v[S.frame])) {
      ctx.fillStyle = '#c0392b';
      ctx.beginPath();
      ctx.arc(g.X(g.s.x_mm[S.frame]), Y(v[S.frame]), 3, 0, 7);
      ctx.fill();
    }
  });
  if (g.s && S.frame < g.n) {
    const x = g.X(g.s.x_mm[S.frame]);
    ctx.strokeStyle = '#c0392b';
    ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, g.c.height); ctx.stroke();
  }
  ctx.fillStyle = '#333';
  ctx.fillText('x [mm]: ' + fmt(g.x0, 3) + ' … ' + fmt(g.x1, 3), g.L, g.c.height - 2);
}
function setupTraces() {
  $('traces').addEventListener('click', (ev) => {
    const g = traceGeometry();
    if (!g.s || g.n === 0) return;
    const rect = g.c.getBoundingClientRect(), cx = (ev.clientX - rect.left) * g.c.width / rect.width;
    let best = 0, bd = Infinity;
    for (let i = 0; i < g.n; ++i) { const d = Math.abs(g.X(g.s.x_mm[i]) - cx); if (d < bd) { bd = d; best = i; } }
    show(best);
  });
}

// ---- transport ---------------------------------------------------------------------------------------
async function play() {
  if (S.playing) return;
  S.playing = true;
  $('b-play').innerHTML = '&#x2016;';
  while (S.playing) {
    const t0 = performance.now();
    if (S.frame + 1 < S.frames) await show(S.frame + 1);
    else if (S.info.mode === 'live' && !['finished', 'failed', 'interrupted'].includes(S.info.run.state)) await sleep(300);
    else break;
    await sleep(Math.max(0, 100 / S.speed - (performance.now() - t0)));
  }
  pause();
}
function pause() {
  S.playing = false;
  $('b-play').innerHTML = '&#x25B6;&#xFE0E;';
}
function setupTransport() {
  $('b-play').onclick = () => (S.playing ? pause() : play());
  $('b-prev').onclick = () => { pause(); show(S.frame - 1); };
  $('b-next').onclick = () => { pause(); show(S.frame + 1); };
  $('b-first').onclick = () => { pause(); show(0); };
  $('b-last').onclick = () => { pause(); show(S.frames - 1); };
  $('speed').onchange = () => { S.speed = parseFloat($('speed').value); };
  $('scrub').oninput = () => show(parseInt($('scrub').value, 10));
  document.addEventListener('keydown', (ev) => {
    if (ev.target.tagName === 'INPUT' && ev.target.type !== 'range' && ev.target.type !== 'checkbox') return;
    if (ev.key === 'ArrowRight') { pause(); show(S.frame + 1); }
    else if (ev.key === 'ArrowLeft') { pause(); show(S.frame - 1); }
    else if (ev.key === 'Home') { pause(); show(0); }
    else if (ev.key === 'End') { pause(); show(S.frames - 1); }
    else if (ev.key === ' ') { S.playing ? pause() : play(); }
    else return;
    ev.preventDefault();
  });
}

// ---- controls --------------------------------------------------------------------------------------
function setupControls() {
  const box = $('layers');
  for (const name of S.info.layers) {
    const l = document.createElement('label');
    l.innerHTML = '<input type="checkbox" id="layer-' + name + '"> ' + name;
    l.title = (S.info.layer_notes || {})[name] || '';
    box.appendChild(l);
    const cb = l.querySelector('input');
    cb.checked = S.layers.has(name);
    cb.onchange = () => { cb.checked ? S.layers.add(name) : S.layers.delete(name); show(S.frame); };
  }
  for (const m of S.info.colour_maps) $('cmap').add(new Option(m, m));
  $('cmap').value = 'viridis';
  $('cmap').onchange = () => { S.cmap = $('cmap').value; show(S.frame); };
  $('force-scale').onchange = () => { const v = parseFloat($('force-scale').value); if (v > 0) { S.forceScale = v; show(S.frame); } };
  $('force-auto').onchange = () => { S.forceAuto = $('force-auto').checked; show(S.frame); };
  $('speed-max').onchange = () => { const v = $('speed-max').value; S.speedMax = v === '' || parseFloat(v) >= 0 ? v : ''; show(S.frame); };
  $('pick-go').onclick = () => { const id = parseInt($('pick-id-input').value, 10); if (id >= 0) pickById(id); };
  $('pick-clear').onclick = () => { S.pickId = null; S.pick = null; renderPick(); };
  const mp4 = () => {
    const p = viewParams();
    p.set('from', $('ex-from').value || '0');
    p.set('to', $('ex-to').value || String(S.frames - 1));
    $('export-mp4').href = '/api/export.mp4?' + p.toString();
  };
  $('export-mp4').onmouseenter = mp4;
  $('export-mp4').onfocus = mp4;
  $('export-mp4').onclick = mp4;
  for (const w of ['start', 'pause', 'step'])
    $('r-' + w).onclick = async () => {
      try { S.info.run = await getJSON('/api/run/' + w, { method: 'POST' }); showRun(); } catch (e) { status(e.message, true); }
    };
}
function showRun() {
  const r = S.info.run;
  if (!r) return;
  $('r-state').textContent = r.state + (r.x_mm ? ' at x = ' + fmt(r.x_mm, 4) + ' mm of ' + fmt(r.distance_mm, 4) : '') + (r.message ? ' — ' + r.message : '');
}
function setFrames(n) {
  S.frames = n;
  $('scrub').max = Math.max(0, n - 1);
  $('ex-to').max = Math.max(0, n - 1);
  if ($('ex-to').value === '' || S.info.mode === 'live') $('ex-to').value = Math.max(0, n - 1);
}
async function poll() {
  for (;;) {
    await sleep(1000);
    try {
      const info = await getJSON('/api/info');
      S.info = info;
      showRun();
      if (info.frames !== S.frames) {
        const wasLast = S.frame >= S.frames - 1;
        setFrames(info.frames);
        await refreshSignals();
        if ($('r-follow').checked && (wasLast || S.playing) && !S.playing) show(S.frames - 1);
        else drawTraces();
      }
      if (['finished', 'failed', 'interrupted'].includes(info.run.state)) break;
    } catch (e) {
      status('server: ' + e.message, true);
    }
  }
}

// ---- the query-string script of the end-to-end test (tests/app/test_serve.cpp) --------------------------
async function scripted() {
  if (Q.has('width')) { S.width = parseFloat(Q.get('width')) || S.width; $('cam-width').value = S.width; }
  if (Q.has('frame')) await show(parseInt(Q.get('frame'), 10));
  // the buttons and checkboxes themselves, each followed by the frame it asks for
  for (let i = 0, n = parseInt(Q.get('steps') || '0', 10); i < n; ++i) { $('b-next').click(); await idle(); }
  for (const name of (Q.get('off') || '').split(',').filter(Boolean)) { const cb = $('layer-' + name); if (cb && cb.checked) { cb.click(); await idle(); } }
  for (const name of (Q.get('on') || '').split(',').filter(Boolean)) { const cb = $('layer-' + name); if (cb && !cb.checked) { cb.click(); await idle(); } }
  if (Q.has('click')) {
    // a real click on the image, at an image pixel: the page maps it to the world itself
    const [px, py] = Q.get('click').split(',').map(Number);
    const img = $('frame'), rect = img.getBoundingClientRect();
    const cx = rect.left + px * rect.width / S.view.width_px, cy = rect.top + py * rect.height / S.view.height_px;
    img.dispatchEvent(new MouseEvent('mousedown', { clientX: cx, clientY: cy, bubbles: true }));
    window.dispatchEvent(new MouseEvent('mouseup', { clientX: cx, clientY: cy, bubbles: true }));
    for (let i = 0; i < 100 && !S.pick; ++i) await sleep(20);
    await idle();
  }
  if (Q.has('pick')) await pickById(parseInt(Q.get('pick'), 10));
  if (Q.has('then')) await show(S.frame + parseInt(Q.get('then'), 10));  // follow the picked grain
  const txt = (id) => ($(id) ? $(id).textContent : null);
  const result = {
    frame: S.frame, frames: S.frames, layers: [...S.layers].sort(),
    img: $('frame').naturalWidth + 'x' + $('frame').naturalHeight,
    pick: { id: txt('pick-id'), x_mm: txt('pick-x'), y_mm: txt('pick-y'), vx_mm_s: txt('pick-vx'), vy_mm_s: txt('pick-vy'),
            sum_x: txt('pick-sx'), sum_y: txt('pick-sy'), weight: txt('pick-w'),
            contacts: [...document.querySelectorAll('#pick-contacts tr.contact')].map((r) => ({
              with: r.children[0].textContent, fn: r.querySelector('.fn').textContent, ft: r.querySelector('.ft').textContent })) },
    traces: S.signals ? S.signals.x_mm.length : 0,
  };
  $('test-result').textContent = JSON.stringify(result);
  document.title = 'sandslider viewer: done';
}

async function main() {
  try {
    S.info = await getJSON('/api/info');
  } catch (e) {
    status('cannot reach the server: ' + e.message, true);
    return;
  }
  const info = S.info;
  $('title').textContent = info.scene + ' — ' + (info.mode === 'live' ? 'live run' : info.recording);
  S.layers = new Set(info.default_layers);
  S.width = info.view_width_mm;
  $('cam-width').value = S.width;
  setupControls();
  setupTransport();
  setupCamera();
  setupTraces();
  setFrames(info.frames);
  if (info.mode === 'live') { $('live').hidden = false; showRun(); poll(); }
  await refreshSignals().catch((e) => status(e.message, true));
  if (S.frames > 0) await show(0);
  else status('waiting for the first frame…');
  if (Q.get('test') === '1') await scripted();
}
main();
