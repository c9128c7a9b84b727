// clrender's viewer page (docs/viewer.md). Plain browser JavaScript, no
// framework: it keeps a scene in the scene format (docs/scene_format.md),
// edits it with the mouse and the controls, and sends it whole over
// /api/stream; frames come back as RGBA pixels.
'use strict';
(() => {
  const token = new URLSearchParams(location.search).get('token') || '';
  const $ = (id) => document.getElementById(id);
  const canvas = $('image');
  const ctx = canvas.getContext('2d');
  const tfCanvas = $('tf');
  const tfCtx = tfCanvas.getContext('2d');
  const colCanvas = $('tfcolors');
  const colCtx = colCanvas.getContext('2d');

  let scene = null;      // the scene as the page edits it (full-resolution size)
  let initialScene = null;
  let state = null;      // the last "state" message: histogram, tf, presets
  let tf = null;         // the transfer function being edited (inline format)
  let adoptTf = true;    // take the server's transfer function into the editor
  let ws = null;
  // Requests sent and not yet answered, by id. Answers come in order and the
  // server may drop a frame a newer one supersedes, so an answer to id N
  // answers every request up to N.
  let nextId = 1, lastSent = null, outstanding = [], dirty = false, wantLow = false;
  let lastFrame = null, frameCount = 0;
  let interacting = false, restTimer = 0, lastMessageTime = 0;
  let pan = [0, 0];      // in units of the bounding sphere's radius
  let fullW = 512, fullH = 512;
  const arrivals = [];

  const clone = (v) => JSON.parse(JSON.stringify(v));
  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
  function showMessage(text) { $('message').textContent = text || ''; }

  function api(path, options = {}) {
    options.headers = Object.assign({ Authorization: 'Bearer ' + token }, options.headers || {});
    return fetch(path, options);
  }

  // ---- the camera ------------------------------------------------------
  function box() {
    if (!state || !state.histogram) return null;
    return { min: state.histogram.box_min, max: state.histogram.box_max };
  }

  // The orbit camera of host/render/camera.cpp, moved by `pan` in the image
  // plane: an explicit eye / look-at / up once panned.
  function applyCamera(s) {
    delete s.eye; delete s['look-at']; delete s.up;
    const b = box();
    if (!b || (pan[0] === 0 && pan[1] === 0)) return;
    const c = [0, 1, 2].map((k) => 0.5 * (b.min[k] + b.max[k]));
    const radius = 0.5 * Math.hypot(b.max[0] - b.min[0], b.max[1] - b.min[1], b.max[2] - b.min[2]);
    const az = (s.azimuth || 0) * Math.PI / 180, el = (s.elevation || 0) * Math.PI / 180;
    const toEye = [Math.sin(az) * Math.cos(el), Math.sin(el), Math.cos(az) * Math.cos(el)];
    const up = [-Math.sin(az) * Math.sin(el), Math.cos(el), -Math.cos(az) * Math.sin(el)];
    const f = [-toEye[0], -toEye[1], -toEye[2]];
    const right = [f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]];
    const fov = (s.fov || 30) * Math.PI / 180;
    const dist = s.projection === 'orthographic' ? 2 * radius + 1e-9 : radius / Math.sin(fov / 2);
    const look = [0, 1, 2].map((k) => c[k] + radius * (pan[0] * right[k] + pan[1] * up[k]));
    s['look-at'] = look;
    s.eye = [0, 1, 2].map((k) => look[k] + dist * toEye[k]);
    s.up = up;
  }

  function sceneToSend(low) {
    const s = clone(scene);
    applyCamera(s);
    const w = low ? Math.max(32, Math.round(fullW / 2)) : fullW;
    const h = low ? Math.max(32, Math.round(fullH / 2)) : fullH;
    s.size = w + 'x' + h;
    return s;
  }

  // ---- the stream ------------------------------------------------------
  function request(low) {
    if (!scene) return;
    if (!ws || ws.readyState !== WebSocket.OPEN || outstanding.length >= 2) {
      dirty = true;
      wantLow = low;
      return;
    }
    const id = nextId++;
    lastSent = { id, low };
    ws.send(JSON.stringify({ id, scene: sceneToSend(low) }));
    outstanding.push(id);
    if (outstanding.length === 1) lastMessageTime = performance.now();
  }

  function afterAnswer(id) {
    outstanding = outstanding.filter((k) => k > id);
    lastMessageTime = performance.now();
    if (dirty) { dirty = false; request(wantLow && interacting); }
  }

  function onFrame(buffer) {
    const v = new DataView(buffer);
    const magic = String.fromCharCode(v.getUint8(0), v.getUint8(1), v.getUint8(2), v.getUint8(3));
    if (magic !== 'CLRF') return;
    const id = v.getUint32(4, true), w = v.getUint32(8, true), h = v.getUint32(12, true);
    const kernelMs = v.getFloat64(16, true), wallMs = v.getFloat64(24, true);
    const samples = Number(v.getBigUint64(32, true));
    const rgba = new Uint8ClampedArray(buffer, 40, w * h * 4);
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    ctx.putImageData(new ImageData(rgba, w, h), 0, 0);
    lastFrame = { id, width: w, height: h, rgba };
    frameCount++;
    const now = performance.now();
    arrivals.push(now);
    while (arrivals.length && now - arrivals[0] > 1000) arrivals.shift();
    $('fps').textContent = arrivals.length + ' fps';
    $('msps').textContent = (kernelMs > 0 ? (samples / (kernelMs * 1e3)).toFixed(1) : '–') + ' Msamples/s';
    $('frame').textContent = w + '×' + h + ', ' + kernelMs.toFixed(1) + ' ms kernel, ' +
      wallMs.toFixed(1) + ' ms in all';
    showMessage('');
    afterAnswer(id);
  }

  function onText(text) {
    let m;
    try { m = JSON.parse(text); } catch (e) { return; }
    if (m.type === 'state') {
      state = m;
      if (adoptTf || !tf) {
        tf = clone(m.tf);
        adoptTf = false;
        // The curve's vertical range: a round number above its highest point.
        const top = Math.max(...tf.attenuation.map((a) => a[1]), 1e-3) * 1.25;
        const step = Math.pow(10, Math.floor(Math.log10(top)));
        $('taumax').value = Number((Math.ceil(top / step) * step).toPrecision(3));
      }
      fillPresets();
      drawTf();
      renderIsos();
    } else if (m.type === 'error') {
      showMessage(m.error);
      afterAnswer(m.id || 0);
    }
  }

  function connect() {
    const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host +
      '/api/stream?token=' + encodeURIComponent(token);
    ws = new WebSocket(url);
    ws.binaryType = 'arraybuffer';
    ws.onopen = () => { outstanding = []; request(false); };
    ws.onmessage = (e) => (typeof e.data === 'string' ? onText(e.data) : onFrame(e.data));
    ws.onclose = () => { showMessage('connection closed; reconnecting…'); setTimeout(connect, 1000); };
  }

  // A lost answer (never expected) must not stall the page.
  setInterval(() => {
    if (outstanding.length > 0 && performance.now() - lastMessageTime > 10000) {
      outstanding = [];
      request(interacting);
    }
  }, 2000);

  // ---- interaction on the image ----------------------------------------
  const pointers = new Map();
  let gesture = null;

  function startInteraction() {
    interacting = true;
    clearTimeout(restTimer);
  }
  function endInteractionSoon(ms) {
    clearTimeout(restTimer);
    restTimer = setTimeout(() => { interacting = false; request(false); }, ms);
  }
  function orbitMode() {
    delete scene.eye; delete scene['look-at']; delete scene.up;
  }

  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    if (!scene) return;
    canvas.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY });
    gesture = { pan: e.button === 2 || e.shiftKey || e.ctrlKey };
    orbitMode();
    startInteraction();
  });
  canvas.addEventListener('pointermove', (e) => {
    const p = pointers.get(e.pointerId);
    if (!p || !scene) return;
    const rect = canvas.getBoundingClientRect();
    const zoom = scene.zoom || 1;
    if (pointers.size >= 2) {
      // Two fingers: pinch zooms, the midpoint pans.
      const others = [...pointers.entries()].filter(([id]) => id !== e.pointerId);
      const q = others[0][1];
      const before = Math.hypot(p.x - q.x, p.y - q.y);
      const after = Math.hypot(e.clientX - q.x, e.clientY - q.y);
      if (before > 0 && after > 0) scene.zoom = clamp(zoom * after / before, 0.05, 50);
      pan[0] -= (e.clientX - p.x) / rect.height / zoom;
      pan[1] += (e.clientY - p.y) / rect.height / zoom;
    } else {
      const dx = e.clientX - p.x, dy = e.clientY - p.y;
      if (gesture && gesture.pan) {
        pan[0] -= 2 * dx / rect.height / zoom;
        pan[1] += 2 * dy / rect.height / zoom;
      } else {
        scene.azimuth = ((scene.azimuth || 0) - dx * 0.5) % 360;
        scene.elevation = clamp((scene.elevation || 0) + dy * 0.5, -89, 89);
      }
    }
    p.x = e.clientX; p.y = e.clientY;
    request(true);
  });
  const release = (e) => {
    if (!pointers.delete(e.pointerId)) return;
    if (pointers.size === 0) endInteractionSoon(0);
  };
  canvas.addEventListener('pointerup', release);
  canvas.addEventListener('pointercancel', release);
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    if (!scene) return;
    startInteraction();
    scene.zoom = clamp((scene.zoom || 1) * Math.exp(-e.deltaY * 0.001), 0.05, 50);
    request(true);
    endInteractionSoon(250);
  }, { passive: false });

  // ---- the transfer-function editor ------------------------------------
  function domain() {
    if (tf && tf.domain) return tf.domain;
    if (state) return [state.histogram.min, state.histogram.max];
    return [0, 1];
  }
  function tauMax() { return Math.max(1e-6, Number($('taumax').value) || 1); }
  const hex = (rgb) => '#' + rgb.map((c) => Math.round(clamp(c, 0, 1) * 255).toString(16).padStart(2, '0')).join('');
  const fromHex = (h) => [1, 3, 5].map((i) => parseInt(h.substr(i, 2), 16) / 255);
  function colorAt(x) {
    const c = tf.colors;
    if (x <= c[0][0]) return c[0].slice(1);
    for (let i = 1; i < c.length; i++) {
      if (x <= c[i][0]) {
        const t = (x - c[i - 1][0]) / (c[i][0] - c[i - 1][0]);
        return [1, 2, 3].map((k) => c[i - 1][k] + t * (c[i][k] - c[i - 1][k]));
      }
    }
    return c[c.length - 1].slice(1);
  }
  function isoX(iso) { const [lo, hi] = domain(); return (iso.value - lo) / (hi - lo); }

  function drawTf() {
    const W = tfCanvas.width, H = tfCanvas.height;
    tfCtx.clearRect(0, 0, W, H);
    if (state) {
      const bins = state.histogram.bins;
      const top = Math.log1p(Math.max(...bins));
      const [lo, hi] = domain();
      const hmin = state.histogram.min, hmax = state.histogram.max;
      tfCtx.fillStyle = '#3a3a3c';
      for (let i = 0; i < bins.length; i++) {
        const v0 = hmin + (hmax - hmin) * i / bins.length, v1 = hmin + (hmax - hmin) * (i + 1) / bins.length;
        const x0 = (v0 - lo) / (hi - lo) * W, x1 = (v1 - lo) / (hi - lo) * W;
        const bh = top > 0 ? Math.log1p(bins[i]) / top * H : 0;
        tfCtx.fillRect(x0, H - bh, Math.max(1, x1 - x0), bh);
      }
    }
    if (!tf) return;
    const tm = tauMax();
    tfCtx.strokeStyle = '#f2f2f7';
    tfCtx.lineWidth = 1.5;
    tfCtx.beginPath();
    const a = tf.attenuation;
    tfCtx.moveTo(0, H - clamp(a[0][1] / tm, 0, 1) * H);
    for (const [x, t] of a) tfCtx.lineTo(x * W, H - clamp(t / tm, 0, 1) * H);
    tfCtx.lineTo(W, H - clamp(a[a.length - 1][1] / tm, 0, 1) * H);
    tfCtx.stroke();
    for (const [x, t] of a) {
      tfCtx.fillStyle = hex(colorAt(x));
      tfCtx.beginPath();
      tfCtx.arc(x * W, H - clamp(t / tm, 0, 1) * H, 5, 0, 2 * Math.PI);
      tfCtx.fill();
      tfCtx.strokeStyle = '#fff';
      tfCtx.stroke();
    }
    for (const iso of tf.isosurfaces || []) {
      const x = isoX(iso) * W;
      tfCtx.strokeStyle = hex(iso.color || [1, 1, 1]);
      tfCtx.setLineDash([4, 3]);
      tfCtx.beginPath(); tfCtx.moveTo(x, 0); tfCtx.lineTo(x, H); tfCtx.stroke();
      tfCtx.setLineDash([]);
      tfCtx.fillStyle = tfCtx.strokeStyle;
      tfCtx.beginPath(); tfCtx.moveTo(x - 5, 0); tfCtx.lineTo(x + 5, 0); tfCtx.lineTo(x, 8); tfCtx.fill();
      tfCtx.fillText((iso.opacity).toFixed(2), x + 4, 18);
    }
    const CW = colCanvas.width, CH = colCanvas.height;
    for (let px = 0; px < CW; px++) {
      colCtx.fillStyle = hex(colorAt((px + 0.5) / CW));
      colCtx.fillRect(px, 0, 1, CH);
    }
    for (const c of tf.colors) {
      const x = c[0] * CW;
      colCtx.fillStyle = hex(c.slice(1));
      colCtx.strokeStyle = '#000';
      colCtx.fillRect(x - 4, 2, 8, CH - 4);
      colCtx.strokeRect(x - 4, 2, 8, CH - 4);
    }
  }

  // The editor's transfer function becomes the scene's, inline.
  function commitTf(low) {
    scene.tf = clone(tf);
    delete scene['tf-preset'];
    delete scene.iso;
    drawTf();
    request(low);
  }

  // Moving point i of `list` to x keeps positions strictly increasing.
  function moveX(list, i, x) {
    const lo = i > 0 ? list[i - 1][0] + 1e-4 : 0;
    const hi = i < list.length - 1 ? list[i + 1][0] - 1e-4 : 1;
    list[i][0] = clamp(x, lo, hi);
  }
  function insertPoint(list, row) {
    let i = 0;
    while (i < list.length && list[i][0] < row[0]) i++;
    if ((i < list.length && Math.abs(list[i][0] - row[0]) < 1e-4) ||
        (i > 0 && Math.abs(list[i - 1][0] - row[0]) < 1e-4)) return -1;
    list.splice(i, 0, row);
    return i;
  }
  function canvasPos(c, e) {
    const r = c.getBoundingClientRect();
    return [(e.clientX - r.left) * c.width / r.width, (e.clientY - r.top) * c.height / r.height];
  }

  let tfDrag = null;
  tfCanvas.addEventListener('contextmenu', (e) => e.preventDefault());
  tfCanvas.addEventListener('pointerdown', (e) => {
    if (!tf) return;
    const [px, py] = canvasPos(tfCanvas, e);
    const W = tfCanvas.width, H = tfCanvas.height, tm = tauMax();
    const a = tf.attenuation;
    let best = -1, bestD = 9;
    a.forEach(([x, t], i) => {
      const d = Math.hypot(x * W - px, H - clamp(t / tm, 0, 1) * H - py);
      if (d < bestD) { best = i; bestD = d; }
    });
    if (best >= 0) {
      if (e.button === 2) {
        if (a.length > 1) { a.splice(best, 1); commitTf(false); }
        return;
      }
      tfDrag = { kind: 'tau', index: best };
    } else {
      const isos = tf.isosurfaces || [];
      const k = isos.findIndex((iso) => Math.abs(isoX(iso) * W - px) < 5);
      if (k < 0) return;
      if (e.button === 2) { isos.splice(k, 1); renderIsos(); commitTf(false); return; }
      tfDrag = { kind: 'iso', index: k };
    }
    tfCanvas.setPointerCapture(e.pointerId);
    startInteraction();
  });
  tfCanvas.addEventListener('pointermove', (e) => {
    if (!tfDrag) return;
    const [px, py] = canvasPos(tfCanvas, e);
    const W = tfCanvas.width, H = tfCanvas.height;
    if (tfDrag.kind === 'tau') {
      moveX(tf.attenuation, tfDrag.index, px / W);
      tf.attenuation[tfDrag.index][1] = Math.max(0, (H - py) / H * tauMax());
    } else {
      const [lo, hi] = domain();
      tf.isosurfaces[tfDrag.index].value = lo + clamp(px / W, 0, 1) * (hi - lo);
      renderIsos();
    }
    commitTf(true);
  });
  const tfRelease = () => { if (tfDrag) { tfDrag = null; endInteractionSoon(0); } };
  tfCanvas.addEventListener('pointerup', tfRelease);
  tfCanvas.addEventListener('pointercancel', tfRelease);
  tfCanvas.addEventListener('dblclick', (e) => {
    if (!tf) return;
    const [px, py] = canvasPos(tfCanvas, e);
    const x = clamp(px / tfCanvas.width, 0, 1);
    const t = Math.max(0, (tfCanvas.height - py) / tfCanvas.height * tauMax());
    if (insertPoint(tf.attenuation, [x, t]) >= 0) commitTf(false);
  });

  let colDrag = null, colPicked = -1;
  colCanvas.addEventListener('contextmenu', (e) => e.preventDefault());
  colCanvas.addEventListener('pointerdown', (e) => {
    if (!tf) return;
    const [px] = canvasPos(colCanvas, e);
    const i = tf.colors.findIndex((c) => Math.abs(c[0] * colCanvas.width - px) < 6);
    if (i < 0) return;
    if (e.button === 2) {
      if (tf.colors.length > 1) { tf.colors.splice(i, 1); commitTf(false); }
      return;
    }
    colDrag = { index: i, moved: false, x: px };
    colCanvas.setPointerCapture(e.pointerId);
  });
  colCanvas.addEventListener('pointermove', (e) => {
    if (!colDrag) return;
    const [px] = canvasPos(colCanvas, e);
    if (!colDrag.moved && Math.abs(px - colDrag.x) < 3) return;
    if (!colDrag.moved) { colDrag.moved = true; startInteraction(); }
    moveX(tf.colors, colDrag.index, px / colCanvas.width);
    commitTf(true);
  });
  colCanvas.addEventListener('pointerup', () => {
    if (!colDrag) return;
    if (colDrag.moved) {
      endInteractionSoon(0);
    } else {
      colPicked = colDrag.index;
      $('colorpick').value = hex(tf.colors[colPicked].slice(1));
      $('colorpick').click();
    }
    colDrag = null;
  });
  colCanvas.addEventListener('dblclick', (e) => {
    if (!tf) return;
    const [px] = canvasPos(colCanvas, e);
    const x = clamp(px / colCanvas.width, 0, 1);
    if (insertPoint(tf.colors, [x, ...colorAt(x)]) >= 0) commitTf(false);
  });
  $('colorpick').addEventListener('input', (e) => {
    if (colPicked < 0 || !tf.colors[colPicked]) return;
    tf.colors[colPicked] = [tf.colors[colPicked][0], ...fromHex(e.target.value)];
    commitTf(false);
  });
  $('taumax').addEventListener('input', drawTf);

  function renderIsos() {
    const box = $('isos');
    box.textContent = '';
    if (!tf) return;
    (tf.isosurfaces || []).forEach((iso, i) => {
      const row = document.createElement('div');
      row.className = 'iso';
      const value = Object.assign(document.createElement('input'), { type: 'number', step: 'any', value: iso.value, title: 'value' });
      const opacity = Object.assign(document.createElement('input'), { type: 'number', step: 0.05, min: 0, max: 1, value: iso.opacity, title: 'opacity' });
      const color = Object.assign(document.createElement('input'), { type: 'color', value: hex(iso.color || [1, 1, 1]), title: 'colour' });
      const del = Object.assign(document.createElement('button'), { textContent: '×', title: 'delete' });
      value.onchange = () => { iso.value = Number(value.value); commitTf(false); };
      opacity.onchange = () => { iso.opacity = clamp(Number(opacity.value), 0, 1); commitTf(false); };
      color.oninput = () => { iso.color = fromHex(color.value); commitTf(false); };
      del.onclick = () => { tf.isosurfaces.splice(i, 1); renderIsos(); commitTf(false); };
      row.append('value', value, 'opacity', opacity, color, del);
      box.append(row);
    });
  }
  $('addiso').onclick = () => {
    if (!tf) return;
    const [lo, hi] = domain();
    (tf.isosurfaces = tf.isosurfaces || []).push({ value: 0.5 * (lo + hi), opacity: 0.5, color: [1, 1, 1] });
    renderIsos();
    commitTf(false);
  };

  function fillPresets() {
    const select = $('preset');
    if (select.options.length > 1 || !state || !state.presets) return;
    for (const p of state.presets) {
      select.append(Object.assign(document.createElement('option'), { value: p.name, textContent: p.name, title: p.description }));
    }
  }
  $('preset').onchange = (e) => {
    if (!e.target.value) return;
    delete scene.tf; delete scene.iso;
    scene['tf-preset'] = e.target.value;
    adoptTf = true;
    request(false);
  };
  $('pvfile').onchange = async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    try {
      scene.tf = JSON.parse(await file.text());
      delete scene['tf-preset']; delete scene.iso;
      adoptTf = true;
      request(false);
    } catch (err) { showMessage(file.name + ': ' + err.message); }
    e.target.value = '';
  };

  // ---- settings --------------------------------------------------------
  const keyed = [...document.querySelectorAll('[data-key]')];
  for (const el of keyed) {
    el.addEventListener('change', () => {
      scene[el.dataset.key] = el.type === 'number' ? Number(el.value) : el.value;
      request(false);
    });
  }
  $('lights').onchange = (e) => {
    const v = e.target.value;
    if (!v) delete scene.light;
    else scene.light = v === '2' ? ['0.3,0.6,1', '-0.6,-0.2,1:#ffddbb:0.5'] : [v];
    request(false);
  };
  $('background').onchange = (e) => {
    if (e.target.value) scene.background = e.target.value; else delete scene.background;
    request(false);
  };
  function applyClip(low) {
    const axis = $('clipaxis').value, b = box();
    if (axis === '' || !b) { delete scene.clip; request(low); return; }
    const k = Number(axis);
    const d = b.min[k] + Number($('clippos').value) * (b.max[k] - b.min[k]);
    const n = [0, 0, 0]; n[k] = 1;
    scene.clip = [n.join(',') + ',' + d];
    request(low);
  }
  $('clipaxis').onchange = () => applyClip(false);
  $('clippos').oninput = () => { startInteraction(); applyClip(true); };
  $('clippos').onchange = () => { endInteractionSoon(0); };
  $('spacing').oninput = () => {
    const s = Number(Math.pow(10, Number($('spacing').value)).toPrecision(3));
    $('ssval').textContent = s;
    scene['spacing-scale'] = s;
    startInteraction();
    request(true);
  };
  $('spacing').onchange = () => endInteractionSoon(0);
  $('reset').onclick = () => {
    for (const k of ['azimuth', 'elevation', 'zoom', 'eye', 'look-at', 'up']) {
      if (k in initialScene) scene[k] = clone(initialScene[k]); else delete scene[k];
    }
    pan = [0, 0];
    request(false);
  };

  function initControls() {
    for (const el of keyed) {
      if (el.dataset.key in scene) el.value = scene[el.dataset.key];
    }
    const bg = $('background');
    if (scene.background && ![...bg.options].some((o) => o.value === scene.background)) {
      bg.append(Object.assign(document.createElement('option'), { value: scene.background, textContent: scene.background }));
    }
    bg.value = scene.background || '';
    const ss = scene['spacing-scale'] || 1;
    $('spacing').value = Math.log10(ss);
    $('ssval').textContent = ss;
    const m = /^(\d+)x(\d+)$/.exec(scene.size || '512x512');
    fullW = m ? Number(m[1]) : 512;
    fullH = m ? Number(m[2]) : 512;
    canvas.style.aspectRatio = fullW + ' / ' + fullH;
  }

  // ---- files -----------------------------------------------------------
  function download(name, blob) {
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = name;
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  }
  function sceneText() { return JSON.stringify(sceneToSend(false), null, 2) + '\n'; }
  $('savescene').onclick = () => download('scene.json', new Blob([sceneText()], { type: 'application/json' }));
  $('saveimage').onclick = () => canvas.toBlob((b) => download('clrender.png', b), 'image/png');
  $('loadscene').onchange = async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    e.target.value = '';
    const res = await api('/api/scene', { method: 'PUT', body: await file.text() });
    const body = await res.json().catch(() => ({ error: 'unreadable answer' }));
    if (!res.ok) { showMessage(file.name + ': ' + body.error); return; }
    useScene(body);
  };

  function useScene(s) {
    scene = s;
    initialScene = clone(s);
    pan = [0, 0];
    adoptTf = true;
    delete scene.output;
    initControls();
    request(false);
  }

  // For tests and scripts (tests/browser/test_viewer.py).
  window.clrenderViewer = {
    get scene() { return scene; },
    get tf() { return tf; },
    get frameCount() { return frameCount; },
    get lastFrame() { return lastFrame; },
    sceneText,
    // The full-resolution frame of the latest request is on screen.
    settled() {
      return !!(lastFrame && lastSent && !interacting && !dirty && outstanding.length === 0 &&
                lastFrame.id === lastSent.id && !lastSent.low);
    },
    frameHash() {
      if (!lastFrame) return '';
      let h = 2166136261;
      for (const b of lastFrame.rgba) { h ^= b; h = Math.imul(h, 16777619) >>> 0; }
      return lastFrame.width + 'x' + lastFrame.height + ':' + h.toString(16);
    },
    nonBlank() {
      if (!lastFrame) return 0;
      let n = 0;
      for (let i = 3; i < lastFrame.rgba.length; i += 4) if (lastFrame.rgba[i] > 8) n++;
      return n / (lastFrame.width * lastFrame.height);
    },
  };

  // The menus of keys that take one of a few values list the library's
  // choices (GET /api/keys: the scene format's key table).
  function fillMenus(keys) {
    for (const k of keys) {
      const el = document.querySelector(`select[data-key="${k.name}"]`);
      if (!el || !k.choices.length) continue;
      el.replaceChildren(...k.choices.map((c) =>
        Object.assign(document.createElement('option'), { value: c, textContent: c })));
    }
  }
  const json = (r) => r.json().then((b) => { if (!r.ok) throw new Error(b.error); return b; });
  api('/api/keys').then(json).then(fillMenus)
    .then(() => api('/api/scene')).then(json)
    .then((s) => { useScene(s); connect(); })
    .catch((e) => showMessage('cannot read the scene: ' + e.message));
})();
