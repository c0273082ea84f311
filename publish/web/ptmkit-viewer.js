// ptmkit web viewer, part 2 of 2: the view (zoom, pan, light), its URL, the light widget of
// `ptm view`, mouse, touch and keyboard, and the tiles in view. Needs ptmkit-gl.js first.
//
//   ptmkit.mount(element, {base: 'site/', state: {...}, updateUrl: false}) -> viewer
//   viewer.ready: a promise, resolved when every tile in the first view is drawn
//   ptmkit.mountPage(element): index.html's own mount, with the state from its URL
//   window.ptmkit.ready: the page viewer's ready promise (for tests)
(function (global) {
  'use strict';
  const ptmkit = global.ptmkit || (global.ptmkit = {});
  const G = ptmkit.gl;
  const MODES = ['default', 'diffuse-gain', 'specular', 'normals'];
  const DEFAULTS = {gain: 2, kd: 0.4, ks: 0.7, exponent: 75};
  const ZOOM = [1 / 64, 64], GAIN = [0.1, 20], EXPONENT = [1, 1000];  // render/viewer_state.h
  const WIDGET = {size: 112, margin: 12};  // render/viewer_overlay.h, device pixels
  const MAX_TILES = 160;        // Tile textures kept (each a few MB of GPU memory).
  const MAX_LOADING = 8;        // Tiles fetched at once.
  const HELP = [['drag', 'move the light over the hemisphere (centre: overhead, edge: horizon)'],
    ['arrow keys', 'nudge the light'], ['wheel, pinch', 'zoom about the cursor'],
    ['right drag, shift + drag, two fingers', 'pan'],
    ['1 2 3 4, m', 'mode: default, diffuse-gain, specular, normals; m cycles'],
    ['+ -', 'diffuse gain up, down'], ['] [', 'specular exponent up, down'],
    ['0 or f', 'fit the model to the view'], ['r', 'light from overhead'], ['?', 'this help; Esc closes it']];

  const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
  const lightFromUv = (u, v) => {
    const r = Math.hypot(u, v);
    if (r > 1) u /= r, v /= r;
    return [u, v, Math.sqrt(Math.max(0, 1 - u * u - v * v))];
  };

  // ---- the URL ----------------------------------------------------------------------------
  function numbers(text, count) {
    const parts = String(text).split(',');
    if (parts.length !== count || parts.some((p) => p.trim() === '')) return null;
    const v = parts.map(Number);
    return v.every(Number.isFinite) ? v : null;
  }

  // The state the query string asks for, and a message for each parameter it cannot take.
  function parseQuery(search) {
    const state = {}, errors = [];
    const params = new URLSearchParams(search);
    const scalar = (key, lo, hi, what) => {
      const v = Number(params.get(key));
      if (params.get(key).trim() === '' || !Number.isFinite(v) || v < lo || v > hi)
        errors.push(`${key}=${params.get(key)}: ${what}`);
      else state[key] = v;
    };
    for (const key of new Set(params.keys())) {
      const value = params.get(key);
      if (key === 'light') {
        const v = numbers(value, 2);
        if (!v || v[0] * v[0] + v[1] * v[1] > 1 + 1e-9)
          errors.push(`light=${value}: give LU,LV, two numbers with LU\u00b2 + LV\u00b2 \u2264 1 (as ptm render --light takes them)`);
        else state.light = lightFromUv(v[0], v[1]);
      } else if (key === 'mode') {
        if (!MODES.includes(value)) errors.push(`mode=${value}: give one of ${MODES.join(', ')}`);
        else state.mode = value;
      } else if (key === 'gain') scalar(key, GAIN[0], GAIN[1], `give a number from ${GAIN[0]} to ${GAIN[1]}`);
      else if (key === 'kd' || key === 'ks') scalar(key, 0, 100, 'give a number from 0 to 100');
      else if (key === 'exponent') scalar(key, 0, EXPONENT[1], `give a number from 0 to ${EXPONENT[1]}`);
      else if (key === 'zoom') {
        if (value === 'fit') state.zoom = 'fit';
        else scalar(key, ZOOM[0], ZOOM[1], `give fit, or a number from 1/64 to 64 (1: one model pixel a screen pixel)`);
      } else if (key === 'center') {
        const v = numbers(value, 2);
        if (!v) errors.push(`center=${value}: give X,Y in model pixels`);
        else state.center = v;
      } else errors.push(`${key}: not a parameter of this viewer (light, mode, gain, kd, ks, exponent, zoom, center)`);
    }
    return {state, errors};
  }

  function formatQuery(s, fitted) {
    const f = (v, d) => String(Number(v.toFixed(d)));
    const q = [`light=${f(s.light[0], 3)},${f(s.light[1], 3)}`, `mode=${s.mode}`];
    if (s.gain !== DEFAULTS.gain) q.push(`gain=${f(s.gain, 3)}`);
    if (s.kd !== DEFAULTS.kd) q.push(`kd=${f(s.kd, 3)}`);
    if (s.ks !== DEFAULTS.ks) q.push(`ks=${f(s.ks, 3)}`);
    if (s.exponent !== DEFAULTS.exponent) q.push(`exponent=${f(s.exponent, 1)}`);
    q.push(fitted ? 'zoom=fit' : `zoom=${Number(s.zoom.toPrecision(4))}`);
    if (!fitted) q.push(`center=${f(s.center[0], 1)},${f(s.center[1], 1)}`);
    return '?' + q.join('&');
  }

  // ---- the viewer ---------------------------------------------------------------------------
  class Viewer {
    constructor(element, options = {}) {
      this.element = element;
      this.base = options.base || '';
      this.updateUrl = !!options.updateUrl;
      this.requested = Object.assign({}, options.state || {});
      this.stats = {bytes: 0, requests: 0, tilesDrawn: 0, frames: 0, marks: {start: performance.now()}};
      this.tiles = new Map();
      this.loading = 0;
      this.queue = [];
      this.programs = {};
      this.idleWaiters = [];
      this.ready = new Promise((resolve, reject) => { this.resolveReady = resolve; this.rejectReady = reject; });
      this.ready.catch(() => {});
      this.buildDom();
      this.start(options.errors || []).catch((e) => this.fail(e));
    }

    buildDom() {
      const e = this.element;
      e.classList.add('ptmkit-viewer');
      if (!e.hasAttribute('tabindex')) e.tabIndex = 0;
      e.setAttribute('role', 'application');
      e.setAttribute('aria-label', 'Relightable image: drag to move the light, ? for help');
      this.canvas = document.createElement('canvas');
      this.canvas.className = 'ptmkit-gl';
      this.widget = document.createElement('canvas');
      this.widget.className = 'ptmkit-widget';
      this.status = document.createElement('div');
      this.status.className = 'ptmkit-status';
      e.append(this.canvas, this.widget, this.status);
    }

    message(text, fatal) {
      let box = this.element.querySelector('.ptmkit-message');
      if (!box) {
        box = document.createElement('div');
        box.className = 'ptmkit-message';
        box.setAttribute('role', 'alert');
        this.element.append(box);
      }
      box.classList.toggle('ptmkit-fatal', !!fatal);
      box.textContent = text;
      if (!fatal) {
        const close = document.createElement('button');
        close.textContent = 'Close';
        close.addEventListener('click', () => box.remove());
        box.prepend(close);
      }
    }

    fail(error) {
      this.message(String(error && error.message ? error.message : error), true);
      this.rejectReady(error);
    }

    async start(urlErrors) {
      if (urlErrors.length) this.message('This link has parameters the viewer cannot use; it shows their defaults:\n' + urlErrors.join('\n'));
      const gl = this.canvas.getContext('webgl2', {alpha: true, premultipliedAlpha: true, antialias: false,
        preserveDrawingBuffer: true});
      if (!gl) throw new Error('This viewer needs WebGL2, which this browser does not offer or has turned off ' +
        '(hardware acceleration disabled?). Current Firefox, Chrome, Edge and Safari have it.');
      this.gl = gl;
      let response;
      try {
        response = await fetch(this.base + 'model.json');
      } catch (e) {
        throw new Error(location.protocol === 'file:'
          ? 'Opened from a file (file://): this browser does not let the page read its own model and tiles. ' +
            'Serve the folder instead, e.g. python3 -m http.server --directory FOLDER, and open http://127.0.0.1:8000/ (README.txt).'
          : 'Cannot fetch ' + this.base + 'model.json: ' + e.message);
      }
      if (!response.ok) throw new Error('Cannot fetch ' + this.base + 'model.json: HTTP ' + response.status);
      const model = await response.json();
      const problems = G.checkModel(model);
      if (problems.length) throw new Error(problems.join('\n'));
      this.model = model;
      this.maxLevel = model.tiles.levels - 1;
      this.initState();
      this.vao = gl.createVertexArray();
      this.program(this.state.mode);  // Shader errors show before any tile is fetched.
      this.stats.marks.program = performance.now();
      this.installInput();
      new ResizeObserver(() => this.resize()).observe(this.element);
      this.resize();
    }

    initState() {
      const r = this.requested, m = this.model;
      this.state = {light: r.light || [0, 0, 1], mode: r.mode || 'default', gain: r.gain ?? DEFAULTS.gain,
        kd: r.kd ?? DEFAULTS.kd, ks: r.ks ?? DEFAULTS.ks, exponent: r.exponent ?? DEFAULTS.exponent,
        zoom: 1, center: r.center || [m.width / 2, m.height / 2]};
      this.fitted = r.zoom === undefined || r.zoom === 'fit';
      if (!this.fitted) this.state.zoom = r.zoom;
    }

    program(mode) {
      if (!this.programs[mode]) this.programs[mode] = G.buildProgram(this.gl, this.model, mode);
      return this.programs[mode];
    }

    resize() {
      const dpr = global.devicePixelRatio || 1;
      const w = Math.max(1, Math.round(this.element.clientWidth * dpr));
      const h = Math.max(1, Math.round(this.element.clientHeight * dpr));
      for (const c of [this.canvas, this.widget]) if (c.width !== w || c.height !== h) c.width = w, c.height = h;
      if (this.fitted) this.fit();
      this.redraw();
    }

    // ---- the view's maths (render/viewer_state.cpp) -----------------------------------------
    fit() {
      const m = this.model;
      this.state.zoom = clamp(Math.min(this.canvas.width / m.width, this.canvas.height / m.height), ZOOM[0], ZOOM[1]);
      this.state.center = [m.width / 2, m.height / 2];
      this.fitted = true;
    }
    // Screen (device pixel) of model pixel p: p * zoom + offset, the offset in whole pixels so
    // that texels land on pixels at zoom 1 (and 1/2, 1/4 ...).
    offset() {
      const s = this.state;
      return [Math.round(this.canvas.width / 2 - s.center[0] * s.zoom), Math.round(this.canvas.height / 2 - s.center[1] * s.zoom)];
    }
    screenToModel(x, y) {
      const o = this.offset();
      return [(x - o[0]) / this.state.zoom, (y - o[1]) / this.state.zoom];
    }
    modelToScreen(x, y) {
      const o = this.offset();
      return [x * this.state.zoom + o[0], y * this.state.zoom + o[1]];
    }
    zoomAbout(x, y, factor) {
      const anchor = this.screenToModel(x, y);
      const s = this.state;
      s.zoom = clamp(s.zoom * factor, ZOOM[0], ZOOM[1]);
      s.center = [anchor[0] - (x - this.canvas.width / 2) / s.zoom, anchor[1] - (y - this.canvas.height / 2) / s.zoom];
      this.fitted = false;
      this.changed();
    }
    pan(dx, dy) {
      const s = this.state;
      s.center = [s.center[0] - dx / s.zoom, s.center[1] - dy / s.zoom];
      this.fitted = false;
      this.changed();
    }
    lightFromScreen(x, y) {
      const radius = 0.5 * Math.min(this.canvas.width, this.canvas.height);
      this.state.light = lightFromUv((x - this.canvas.width / 2) / radius, -(y - this.canvas.height / 2) / radius);
      this.changed();
    }
    nudge(du, dv) {
      const l = this.state.light;
      this.state.light = lightFromUv(l[0] + du, l[1] + dv);
      this.changed();
    }
    set(changes) {
      Object.assign(this.state, changes);
      if ('zoom' in changes || 'center' in changes) this.fitted = false;
      if (changes.zoom === 'fit') this.fit();
      this.changed();
    }
    changed() {
      if (this.updateUrl) {
        clearTimeout(this.urlTimer);
        this.urlTimer = setTimeout(() => history.replaceState(null, '', formatQuery(this.state, this.fitted)), 150);
      }
      this.redraw();
    }
    // A promise resolved once the view as it is now is drawn with every tile in it.
    whenIdle() {
      return new Promise((resolve) => { this.idleWaiters.push(resolve); this.redraw(); });
    }

    // ---- tiles -------------------------------------------------------------------------------
    // The level whose pixels are no larger than the screen's, and the tiles of it in view.
    level() {
      const l = this.maxLevel + Math.ceil(Math.log2(this.state.zoom) - 1e-9);
      return clamp(l, 0, this.maxLevel);
    }
    levelSize(level) {
      const d = 2 ** (this.maxLevel - level);
      return [Math.ceil(this.model.width / d), Math.ceil(this.model.height / d)];
    }
    visibleTiles(level) {
      const t = this.model.tiles.tile_size, d = 2 ** (this.maxLevel - level);
      const [lw, lh] = this.levelSize(level);
      const a = this.screenToModel(0, 0), b = this.screenToModel(this.canvas.width, this.canvas.height);
      const c0 = clamp(Math.floor(a[0] / d / t), 0, Math.ceil(lw / t) - 1), c1 = clamp(Math.floor(b[0] / d / t), 0, Math.ceil(lw / t) - 1);
      const r0 = clamp(Math.floor(a[1] / d / t), 0, Math.ceil(lh / t) - 1), r1 = clamp(Math.floor(b[1] / d / t), 0, Math.ceil(lh / t) - 1);
      const out = [];
      if (b[0] <= 0 || b[1] <= 0 || a[0] >= this.model.width || a[1] >= this.model.height) return out;
      for (let r = r0; r <= r1; ++r) for (let c = c0; c <= c1; ++c) out.push(this.tile(level, c, r));
      return out;
    }
    tile(level, col, row) {
      const key = level + '/' + col + '_' + row;
      let tile = this.tiles.get(key);
      if (!tile) this.tiles.set(key, tile = {key, level, col, row, loaded: new Set(), pending: new Set(), failed: false, used: 0});
      return tile;
    }
    // Whether the tile holds every image the mode reads (a failed tile counts as done).
    done(tile) {
      return tile.failed || G.imagesFor(this.model, this.state.mode).every((i) => tile.loaded.has(i));
    }
    request(tile) {
      const missing = G.imagesFor(this.model, this.state.mode).filter((i) => !tile.loaded.has(i) && !tile.pending.has(i));
      if (tile.failed || !missing.length) return;
      missing.forEach((i) => tile.pending.add(i));
      this.queue.push({tile, images: missing});
      this.pump();
    }
    pump() {
      while (this.loading < MAX_LOADING && this.queue.length) {
        const job = this.queue.shift(), tile = job.tile;
        ++this.loading;
        this.load(tile, job.images).then(() => {
          job.images.forEach((i) => tile.loaded.add(i));
          this.stats.marks.firstTile = this.stats.marks.firstTile || performance.now();
          this.stats.marks.lastTile = performance.now();
        }, (e) => {
          tile.failed = true;
          this.message('A tile did not load (' + tile.key + '): ' + e.message);
        }).finally(() => {
          job.images.forEach((i) => tile.pending.delete(i));
          --this.loading;
          this.pump();
          this.redrawLoaded();
        });
      }
    }
    async load(tile, images) {
      const bitmaps = await Promise.all(images.map(async (i) => {
        const image = this.model.images[i];
        const url = `${this.base}${image.name}_files/${tile.level}/${tile.col}_${tile.row}.${image.format}`;
        const response = await fetch(url);
        if (!response.ok) throw new Error(url + ': HTTP ' + response.status);
        const blob = await response.blob();
        this.stats.bytes += blob.size;
        ++this.stats.requests;
        return createImageBitmap(blob, {premultiplyAlpha: 'none', colorSpaceConversion: 'none'});
      }));
      if (!this.tiles.has(tile.key)) return;  // Evicted while loading.
      G.fillTileTexture(this.gl, tile, this.model.images.length, images, bitmaps);
      bitmaps.forEach((b) => b.close && b.close());
      this.evict();
    }
    evict() {
      const ready = [...this.tiles.values()].filter((t) => t.texture && !t.pending.size);
      if (ready.length <= MAX_TILES) return;
      ready.sort((a, b) => a.used - b.used);
      for (const t of ready.slice(0, ready.length - MAX_TILES)) {
        this.gl.deleteTexture(t.texture);
        this.tiles.delete(t.key);
      }
    }

    // ---- drawing -----------------------------------------------------------------------------
    // After a tile arrives: at once when it completes the view, else at most every 250 ms (a
    // frame costs software GL a fifth of a second at 1280x800; one per tile slowed the first
    // view by seconds).
    redrawLoaded() {
      if (this.queue.length === 0 && this.loading === 0) { clearTimeout(this.loadTimer); this.loadTimer = null; this.redraw(); return; }
      if (!this.loadTimer) this.loadTimer = setTimeout(() => { this.loadTimer = null; this.redraw(); }, 250);
    }
    redraw() {
      if (!this.model || this.frameRequested) return;
      this.frameRequested = true;
      requestAnimationFrame(() => { this.frameRequested = false; this.draw(); });
    }
    draw() {
      const gl = this.gl, s = this.state;
      const level = this.level(), wanted = this.visibleTiles(level);
      const stamp = ++this.stats.frames;
      wanted.forEach((t) => { t.used = stamp; this.request(t); });
      const complete = wanted.every((t) => this.done(t));
      const drawable = (t) => !t.failed && t.texture && G.imagesFor(this.model, s.mode).every((i) => t.loaded.has(i));
      // Until the level is complete, coarser tiles already loaded stand in (coarse first).
      const layers = [];
      if (!complete)
        for (let l = 0; l < level; ++l) layers.push(this.visibleTiles(l).filter(drawable));
      layers.push(wanted.filter(drawable));
      gl.viewport(0, 0, this.canvas.width, this.canvas.height);
      gl.clearColor(0, 0, 0, 0);
      gl.clear(gl.COLOR_BUFFER_BIT);
      const prog = this.program(s.mode);
      gl.useProgram(prog.program);
      gl.bindVertexArray(this.vao);
      G.setFrameUniforms(gl, prog, this.model, s);
      const o = this.offset();
      gl.uniform3f(prog.loc.u_view, o[0], o[1], s.zoom);
      gl.uniform2f(prog.loc.u_canvas, this.canvas.width, this.canvas.height);
      gl.uniform1i(prog.loc.u_tiles, 0);
      gl.activeTexture(gl.TEXTURE0);
      for (const tiles of layers) for (const t of tiles) this.drawTile(prog, t);
      this.drawWidget();
      this.status.textContent = this.statusText(level);
      if (complete) {
        this.stats.tilesDrawn = wanted.length;
        const waiters = this.idleWaiters.splice(0);
        const info = {tiles: wanted.length, level, bytes: this.stats.bytes, requests: this.stats.requests,
          ms: performance.now()};  // From the navigation's start (the page's time origin).
        if (!this.readyDone) {
          this.readyDone = true;
          this.stats.marks.ready = performance.now();
          info.marks = this.stats.marks;
          this.resolveReady(info);
        }
        waiters.forEach((w) => w(info));
      }
    }
    drawTile(prog, t) {
      const gl = this.gl, size = this.model.tiles.tile_size, d = 2 ** (this.maxLevel - t.level);
      const [lw, lh] = this.levelSize(t.level);
      const x0 = Math.max(0, t.col * size - this.model.tiles.overlap), y0 = Math.max(0, t.row * size - this.model.tiles.overlap);
      // The tile's core in model pixels, clipped to the model.
      const q = [t.col * size * d, t.row * size * d, Math.min(lw, (t.col + 1) * size) * d, Math.min(lh, (t.row + 1) * size) * d];
      gl.uniform4f(prog.loc.u_quad, q[0], q[1], Math.min(q[2], this.model.width), Math.min(q[3], this.model.height));
      gl.uniform4f(prog.loc.u_uvmap, 1 / (d * t.width), 1 / (d * t.height), -x0 / t.width, -y0 / t.height);
      gl.bindTexture(gl.TEXTURE_2D_ARRAY, t.texture);
      gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
    }
    statusText(level) {
      const s = this.state, l = s.light;
      let mode = s.mode;
      if (s.mode === 'diffuse-gain') mode += ' ' + s.gain.toFixed(2);
      if (s.mode === 'specular') mode += ` kd ${s.kd.toFixed(2)} ks ${s.ks.toFixed(2)} exponent ${s.exponent.toFixed(0)}`;
      return `${mode} | light (${l[0].toFixed(3)}, ${l[1].toFixed(3)}, ${l[2].toFixed(3)}) | zoom ${(s.zoom * 100).toFixed(0)}%` +
        ` | level ${level}/${this.maxLevel}`;
    }
    // The light widget of `ptm view` (render/viewer_overlay.cpp): the hemisphere from above in
    // the bottom-left corner, rings at the horizon and at half radius, a cross, the light's dot.
    drawWidget() {
      const c = this.widget.getContext('2d'), w = this.widget.width, h = this.widget.height;
      c.clearRect(0, 0, w, h);
      const size = Math.min(WIDGET.size, Math.floor(Math.min(w, h) / 3));
      if (size < 24) return;
      const r = size / 2, cx = WIDGET.margin + r, cy = h - WIDGET.margin - r, l = this.state.light;
      c.fillStyle = 'rgba(0,0,0,0.45)';
      c.beginPath(); c.arc(cx, cy, r, 0, 2 * Math.PI); c.fill();
      c.strokeStyle = 'rgba(128,128,128,0.7)';
      c.lineWidth = 1.5;
      c.beginPath(); c.moveTo(cx - r, cy); c.lineTo(cx + r, cy); c.moveTo(cx, cy - r); c.lineTo(cx, cy + r); c.stroke();
      c.strokeStyle = 'rgba(204,204,204,0.9)';
      c.lineWidth = 3;
      c.beginPath(); c.arc(cx, cy, r - 1.5, 0, 2 * Math.PI); c.stroke();
      c.lineWidth = 1.5;
      c.beginPath(); c.arc(cx, cy, r / 2, 0, 2 * Math.PI); c.stroke();
      c.fillStyle = 'rgb(255,217,51)';
      c.strokeStyle = 'black';
      c.beginPath(); c.arc(cx + l[0] * r, cy - l[1] * r, 0.11 * r, 0, 2 * Math.PI); c.fill(); c.stroke();
    }

    // ---- input -------------------------------------------------------------------------------
    installInput() {
      const e = this.element, dpr = () => global.devicePixelRatio || 1;
      const at = (ev) => { const b = this.canvas.getBoundingClientRect(); return [(ev.clientX - b.left) * dpr(), (ev.clientY - b.top) * dpr()]; };
      const pointers = new Map();
      let drag = null;
      e.addEventListener('contextmenu', (ev) => ev.preventDefault());
      e.addEventListener('pointerdown', (ev) => {
        e.focus({preventScroll: true});
        try { e.setPointerCapture(ev.pointerId); } catch (err) { /* A pointer the page made itself. */ }
        pointers.set(ev.pointerId, at(ev));
        if (pointers.size === 2) drag = {kind: 'pinch', ...this.pinch(pointers)};
        else if (ev.button === 0 && !ev.shiftKey) { drag = {kind: 'light'}; this.lightFromScreen(...at(ev)); }
        else drag = {kind: 'pan', last: at(ev)};
        ev.preventDefault();
      });
      e.addEventListener('pointermove', (ev) => {
        if (!pointers.has(ev.pointerId) || !drag) return;
        pointers.set(ev.pointerId, at(ev));
        if (drag.kind === 'light') this.lightFromScreen(...at(ev));
        else if (drag.kind === 'pan') { const p = at(ev); this.pan(p[0] - drag.last[0], p[1] - drag.last[1]); drag.last = p; }
        else if (drag.kind === 'pinch' && pointers.size === 2) {
          const now = this.pinch(pointers);
          this.pan(now.mid[0] - drag.mid[0], now.mid[1] - drag.mid[1]);
          if (drag.distance > 0) this.zoomAbout(now.mid[0], now.mid[1], now.distance / drag.distance);
          Object.assign(drag, now);
        }
      });
      const up = (ev) => {
        pointers.delete(ev.pointerId);
        if (pointers.size === 0) drag = null;
        else if (drag && drag.kind === 'pinch') drag = {kind: 'pan', last: [...pointers.values()][0]};
      };
      e.addEventListener('pointerup', up);
      e.addEventListener('pointercancel', up);
      e.addEventListener('wheel', (ev) => {
        ev.preventDefault();
        const steps = ev.deltaMode === 1 ? -ev.deltaY / 3 : -ev.deltaY / 100;
        this.zoomAbout(...at(ev), Math.pow(1.2, steps));
      }, {passive: false});
      e.addEventListener('keydown', (ev) => { if (this.key(ev.key)) ev.preventDefault(); });
    }
    pinch(pointers) {
      const [a, b] = [...pointers.values()];
      return {mid: [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2], distance: Math.hypot(a[0] - b[0], a[1] - b[1])};
    }
    key(k) {  // The keys of `ptm view` (render/viewer.cpp), plus ? for help.
      const s = this.state, step = 0.05;
      const actions = {
        '1': () => this.set({mode: 'default'}), '2': () => this.set({mode: 'diffuse-gain'}),
        '3': () => this.set({mode: 'specular'}), '4': () => this.set({mode: 'normals'}),
        'm': () => this.set({mode: MODES[(MODES.indexOf(s.mode) + 1) % MODES.length]}),
        '+': () => this.set({gain: clamp(s.gain * 1.1, GAIN[0], GAIN[1])}), '=': () => actions['+'](),
        '-': () => this.set({gain: clamp(s.gain / 1.1, GAIN[0], GAIN[1])}),
        ']': () => this.set({exponent: clamp(s.exponent * 1.2, EXPONENT[0], EXPONENT[1])}),
        '[': () => this.set({exponent: clamp(s.exponent / 1.2, EXPONENT[0], EXPONENT[1])}),
        'ArrowLeft': () => this.nudge(-step, 0), 'ArrowRight': () => this.nudge(step, 0),
        'ArrowUp': () => this.nudge(0, step), 'ArrowDown': () => this.nudge(0, -step),
        '0': () => { this.fit(); this.changed(); }, 'f': () => actions['0'](),
        'r': () => this.set({light: [0, 0, 1]}), '?': () => this.toggleHelp(),
        'Escape': () => this.toggleHelp(false),
      };
      if (!actions[k]) return false;
      actions[k]();
      return true;
    }
    toggleHelp(show) {
      let help = this.element.querySelector('.ptmkit-help');
      if (!help) {
        help = document.createElement('div');
        help.className = 'ptmkit-help';
        help.hidden = true;
        const table = document.createElement('table');
        for (const [keys, what] of HELP) {
          const row = table.insertRow();
          row.insertCell().textContent = keys;
          row.insertCell().textContent = what;
        }
        const title = document.createElement('p');
        title.textContent = 'Relighting viewer (ptmkit). The address bar holds the view: copy it to link to it.';
        help.append(title, table);
        this.element.append(help);
      }
      help.hidden = show === undefined ? !help.hidden : !show;
      return help;
    }

    // Draws `frames` frames, each at a new light, waiting for the GPU after each; for
    // measuring the relighting rate of the view as it is (every tile in it loaded first).
    async benchmark(frames = 60) {
      await this.whenIdle();
      const gl = this.gl, pixel = new Uint8Array(4), start = performance.now();
      for (let i = 0; i < frames; ++i) {
        const a = 2 * Math.PI * i / frames;
        this.state.light = lightFromUv(0.6 * Math.cos(a), 0.6 * Math.sin(a));
        this.draw();
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
      }
      const ms = (performance.now() - start) / frames;
      return {frames, ms_per_frame: ms, fps: 1000 / ms, width: this.canvas.width, height: this.canvas.height};
    }
  }

  ptmkit.Viewer = Viewer;
  ptmkit.parseQuery = parseQuery;
  ptmkit.mount = (element, options) => new Viewer(element, options);
  ptmkit.mountPage = (element) => {
    const {state, errors} = parseQuery(location.search);
    const viewer = new Viewer(element, {base: '', state, errors, updateUrl: true});
    ptmkit.viewer = viewer;
    ptmkit.ready = viewer.ready;
    ptmkit.errors = errors;
    return viewer;
  };
})(window);
