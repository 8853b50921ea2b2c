// ERO's 3D replay player (docs/replay.md), on three.js and its OrbitControls.
//
// EroReplay.mount(element, data) builds the player inside `element` from the data that
// ero::web::ReplayData writes: {replay: the ero.v1.Replay message without its packed arrays,
// time, poses, centre_of_mass: base64 of little-endian float32}. Coordinates are the
// simulation's: metres, z up.
(function (global) {
  'use strict';

  // Base64 of float32 bytes -> Float32Array.
  function decode(base64) {
    const bytes = atob(base64 || '');
    const buffer = new ArrayBuffer(bytes.length);
    const view = new Uint8Array(buffer);
    for (let i = 0; i < bytes.length; ++i) view[i] = bytes.charCodeAt(i);
    return new Float32Array(buffer, 0, Math.floor(bytes.length / 4));
  }

  // A genome node's colour (golden-ratio hues), its copies in lighter and darker shades.
  function partColour(node, copy, copies) {
    const hue = (node * 0.618033988749895 + 0.05) % 1;
    const light = copies > 1 ? 0.35 + 0.35 * (copy / (copies - 1)) : 0.5;
    return new THREE.Color().setHSL(hue, 0.7, light);
  }

  function element(tag, className, text) {
    const e = document.createElement(tag);
    if (className) e.className = className;
    if (text !== undefined) e.textContent = text;
    return e;
  }

  function vec(v) {
    return new THREE.Vector3(v && v.x || 0, v && v.y || 0, v && v.z || 0);
  }

  const BACKGROUND = 0x0d3b56;
  const MIRRORED_EDGE = 0xffa31a;
  const EDGE = 0xffffff;

  function mount(root, data) {
    const replay = data.replay || {};
    const time = decode(data.time);
    const poses = decode(data.poses);
    const com = decode(data.centre_of_mass);
    const parts = replay.parts || [];
    const frames = time.length;
    const result = replay.result || {};

    // The page: the 3D view and a panel of facts and controls.
    root.textContent = '';
    const view = element('div', 'ero-view');
    const panel = element('div', 'ero-panel');
    root.appendChild(view);
    root.appendChild(panel);

    panel.appendChild(element('h1', '', replay.title || 'replay'));
    const facts = element('dl', 'ero-facts');
    function fact(name, value) {
      facts.appendChild(element('dt', '', name));
      const dd = element('dd', '', value);
      facts.appendChild(dd);
      return dd;
    }
    fact('environment', replay.environment || 'water');
    fact('parts', String(parts.length));
    const fitness = Number(result.fitness || 0);
    fact('fitness', fitness.toPrecision(6));
    if (replay.has_recorded_fitness) {
      const recorded = Number(replay.recorded_fitness);
      fact('recorded', recorded.toPrecision(6) + (recorded === fitness ? ' (reproduced)' : ' (differs)'));
    }
    const start = vec(result.start_centre);
    const end = vec(result.final_centre);
    fact('distance', start.distanceTo(end).toFixed(3) + ' m');
    const clock = fact('time', '');
    panel.appendChild(facts);

    const stopReason = result.stop_reason || 'FINISHED';
    if (stopReason !== 'FINISHED') {
      const stopped = element('p', 'ero-stop',
        (stopReason === 'INVALID' ? 'invalid, never simulated: ' : 'stopped by the watchdog (' +
          stopReason.toLowerCase().replace('_', ' ') + ') at ' +
          (frames ? time[frames - 1].toFixed(2) : '0') + ' s: ') + (result.stop_detail || ''));
      panel.appendChild(stopped);
    }

    // Controls: play/pause, speed, the time slider, the camera and the trace.
    const controlsRow = element('div', 'ero-controls');
    const play = element('button', 'ero-play', 'play');
    const speed = element('select', 'ero-speed');
    for (const s of [0.25, 0.5, 1, 2, 4, 8]) {
      const option = element('option', '', s + '\u00d7');
      option.value = String(s);
      if (s === 1) option.selected = true;
      speed.appendChild(option);
    }
    const slider = element('input', 'ero-slider');
    slider.type = 'range';
    slider.min = '0';
    slider.max = String(Math.max(0, frames - 1));
    slider.value = '0';
    function checkbox(label, checked) {
      const l = element('label', 'ero-check');
      const box = element('input');
      box.type = 'checkbox';
      box.checked = checked;
      l.appendChild(box);
      l.appendChild(document.createTextNode(' ' + label));
      controlsRow.appendChild(l);
      return box;
    }
    controlsRow.appendChild(play);
    controlsRow.appendChild(speed);
    controlsRow.appendChild(slider);
    const follow = checkbox('follow', true);
    const showTrace = checkbox('trace', true);
    panel.appendChild(controlsRow);

    // The legend: one colour per genome node, its copies and mirrored copies counted.
    const byNode = new Map();
    for (const p of parts) {
      const entry = byNode.get(p.node) || {copies: 0, mirrored: 0};
      entry.copies += 1;
      if (p.mirrored) entry.mirrored += 1;
      byNode.set(p.node, entry);
    }
    const legend = element('ul', 'ero-legend');
    for (const [node, entry] of [...byNode.entries()].sort((a, b) => a[0] - b[0])) {
      const li = element('li');
      const swatch = element('span', 'ero-swatch');
      swatch.style.background = '#' + partColour(node, 0, 1).getHexString();
      li.appendChild(swatch);
      li.appendChild(document.createTextNode('node ' + node + ': ' + entry.copies +
        (entry.copies === 1 ? ' copy' : ' copies (shades)') +
        (entry.mirrored ? ', ' + entry.mirrored + ' mirrored (orange edges)' : '')));
      legend.appendChild(li);
    }
    panel.appendChild(legend);
    panel.appendChild(element('p', 'ero-hint',
      'drag to turn, scroll to zoom, right-drag to pan; grid squares are 1 m; yellow: the centre of mass'));

    // The scene.
    const renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
    renderer.setPixelRatio(global.devicePixelRatio || 1);
    renderer.setClearColor(BACKGROUND);
    view.appendChild(renderer.domElement);
    const scene = new THREE.Scene();
    scene.background = new THREE.Color(BACKGROUND);
    const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 2000);
    camera.up.set(0, 0, 1);
    scene.add(new THREE.HemisphereLight(0xddeeff, 0x223344, 0.9));
    const sun = new THREE.DirectionalLight(0xffffff, 0.8);
    sun.position.set(3, -5, 10);
    scene.add(sun);

    // Backdrop: the sea floor, or a 1 m grid below the start in open water.
    const backdrop = new THREE.Group();
    scene.add(backdrop);
    // (The barrier container's walls are reference enough.)
    if (!(replay.scenery || []).length) {
      const extent = Math.max(40, 2 * Math.ceil(start.distanceTo(end)) + 20);
      const grid = new THREE.GridHelper(extent, extent, 0x8fc3dc, 0x4f8aa6);
      grid.rotation.x = Math.PI / 2;
      grid.position.set(Math.round((start.x + end.x) / 2), Math.round((start.y + end.y) / 2),
                        replay.floor ? 0.001 : start.z - 2);
      backdrop.add(grid);
    }
    if (replay.floor) {
      const floor = new THREE.Mesh(new THREE.PlaneGeometry(400, 400),
        new THREE.MeshStandardMaterial({color: 0x8a7a55, roughness: 1}));
      floor.position.set(start.x, start.y, 0);
      backdrop.add(floor);
    }
    for (const box of replay.scenery || []) {
      const size = vec(box.size);
      const geometry = new THREE.BoxGeometry(size.x, size.y, size.z);
      const wall = new THREE.Mesh(geometry, new THREE.MeshStandardMaterial({
        color: 0x9fc6d9, transparent: true, opacity: 0.12, depthWrite: false,
        side: THREE.DoubleSide}));
      const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geometry),
        new THREE.LineBasicMaterial({color: 0x9fc6d9}));
      const q = box.rotation && box.rotation.length === 4 ? box.rotation : [1, 0, 0, 0];
      for (const o of [wall, edges]) {
        o.position.copy(vec(box.centre));
        o.quaternion.set(q[1], q[2], q[3], q[0]);
        backdrop.add(o);
      }
    }
    if (replay.target) {
      const target = new THREE.Mesh(new THREE.SphereGeometry(0.4, 24, 16),
        new THREE.MeshStandardMaterial({color: 0xe0403a, emissive: 0x601010}));
      target.position.copy(vec(replay.target));
      backdrop.add(target);
    }
    const startMark = new THREE.Mesh(new THREE.SphereGeometry(0.06, 16, 12),
      new THREE.MeshBasicMaterial({color: 0xfff066}));
    startMark.position.copy(start);
    backdrop.add(startMark);

    // The creature: a box per part, outlined, mirrored copies in orange.
    const creature = new THREE.Group();
    scene.add(creature);
    const meshes = parts.map((p) => {
      const size = vec(p.size);
      const geometry = new THREE.BoxGeometry(size.x, size.y, size.z);
      const mesh = new THREE.Mesh(geometry, new THREE.MeshStandardMaterial({
        color: partColour(p.node, p.copy || 0, byNode.get(p.node).copies),
        roughness: 0.55, metalness: 0.05}));
      mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(geometry),
        new THREE.LineBasicMaterial({color: p.mirrored ? MIRRORED_EDGE : EDGE})));
      creature.add(mesh);
      return mesh;
    });

    // The centre of mass's trace, drawn up to the current frame.
    const traceGeometry = new THREE.BufferGeometry();
    traceGeometry.setAttribute('position', new THREE.BufferAttribute(com, 3));
    const trace = new THREE.Line(traceGeometry, new THREE.LineBasicMaterial({color: 0xfff066}));
    trace.frustumCulled = false;
    scene.add(trace);

    function centre(frame) {
      return frames ? new THREE.Vector3(com[3 * frame], com[3 * frame + 1], com[3 * frame + 2])
                    : start.clone();
    }

    let frame = 0;
    let dirty = true;  // drawn again at the next animation frame (only then: it is costly)
    function setFrame(f) {
      dirty = true;
      frame = Math.max(0, Math.min(frames - 1, f));
      if (frames === 0) frame = 0;
      const base = 7 * parts.length * frame;
      meshes.forEach((mesh, i) => {
        const o = base + 7 * i;
        if (o + 6 >= poses.length) return;
        mesh.position.set(poses[o], poses[o + 1], poses[o + 2]);
        mesh.quaternion.set(poses[o + 4], poses[o + 5], poses[o + 6], poses[o + 3]);
      });
      traceGeometry.setDrawRange(0, frame + 1);
      trace.visible = showTrace.checked;
      if (follow.checked && frames) {
        const delta = centre(frame).sub(orbit.target);
        camera.position.add(delta);
        orbit.target.add(delta);
      }
      slider.value = String(frame);
      const t = frames ? time[frame] : 0;
      const last = frames ? time[frames - 1] : 0;
      clock.textContent = t.toFixed(2) + ' s of ' + last.toFixed(2) + ' s';
    }

    // The camera: looking at the creature from the side and above, far enough to see it.
    const orbit = new THREE.OrbitControls(camera, renderer.domElement);
    const bounds = new THREE.Box3().setFromObject(creature);
    setFrame(0);
    bounds.setFromObject(creature);
    const radius = Math.max(0.5, bounds.getSize(new THREE.Vector3()).length() / 2);
    orbit.target.copy(centre(0));
    camera.position.copy(orbit.target).add(new THREE.Vector3(1.6, -2.4, 2.6).multiplyScalar(radius * 1.6));
    orbit.update();

    function resize() {
      const w = Math.max(1, view.clientWidth);
      const h = Math.max(1, view.clientHeight);
      renderer.setSize(w, h, false);
      renderer.domElement.style.width = '100%';
      renderer.domElement.style.height = '100%';
      camera.aspect = w / h;
      camera.updateProjectionMatrix();
      dirty = true;
    }
    resize();
    global.addEventListener('resize', resize);

    // Playing: simulated time runs at the chosen speed; the last frame pauses.
    let playing = false;
    let simTime = 0;
    let lastClock = null;
    function frameAt(t) {
      let lo = 0, hi = frames - 1;
      while (lo < hi) {
        const mid = (lo + hi + 1) >> 1;
        if (time[mid] <= t) lo = mid; else hi = mid - 1;
      }
      return lo;
    }
    function setPlaying(on) {
      playing = on && frames > 1;
      if (playing && frame >= frames - 1) simTime = 0;
      play.textContent = playing ? 'pause' : 'play';
      lastClock = null;
    }
    play.addEventListener('click', () => setPlaying(!playing));
    slider.addEventListener('input', () => {
      setFrame(Number(slider.value));
      simTime = frames ? time[frame] : 0;
    });
    showTrace.addEventListener('change', () => { trace.visible = showTrace.checked; dirty = true; });
    function render() {
      orbit.update();
      renderer.render(scene, camera);
    }
    let animation = 0;
    let destroyed = false;
    function tick(now) {
      if (destroyed) return;
      if (playing) {
        if (lastClock !== null) simTime += (now - lastClock) / 1000 * Number(speed.value);
        lastClock = now;
        setFrame(frameAt(simTime));
        if (frame >= frames - 1) setPlaying(false);
      }
      // The camera moved (by the user, or still gliding), or the scene changed.
      if (orbit.update() || dirty) {
        renderer.render(scene, camera);
        dirty = false;
      }
      animation = global.requestAnimationFrame(tick);
    }
    // A page opened at #t=SECONDS starts there (the README's pictures).
    const at = /[#&]t=([0-9.]+)/.exec(global.location ? global.location.hash : '');
    if (at && frames) {
      setFrame(frameAt(Number(at[1])));
      simTime = time[frame];
    }
    render();
    animation = global.requestAnimationFrame(tick);

    // Frees the WebGL context (a page may show many replays one after another).
    function destroy() {
      destroyed = true;
      global.cancelAnimationFrame(animation);
      global.removeEventListener('resize', resize);
      orbit.dispose();
      renderer.dispose();
      renderer.forceContextLoss();
      root.textContent = '';
    }

    // What the browser tests read back: the creature's pixels at two moments, the data's
    // sizes and the last centre of mass (docs/replay.md, "Testing the page").
    function pixels() {
      render();
      const gl = renderer.getContext();
      const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      const out = new Uint8Array(4 * w * h);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, out);
      return out;
    }
    function selfTest(errors) {
      const wasFollow = follow.checked;
      backdrop.visible = false;
      trace.visible = false;
      setFrame(0);
      const first = pixels();
      const bg = new THREE.Color(BACKGROUND);
      const bgRgb = [bg.r * 255, bg.g * 255, bg.b * 255];
      let creaturePixels = 0;
      for (let i = 0; i < first.length; i += 4) {
        if (Math.abs(first[i] - bgRgb[0]) + Math.abs(first[i + 1] - bgRgb[1]) +
            Math.abs(first[i + 2] - bgRgb[2]) > 24) ++creaturePixels;
      }
      setFrame(Math.floor((frames - 1) / 2));
      const middle = pixels();
      let changed = 0;
      for (let i = 0; i < first.length; i += 4) {
        if (Math.abs(first[i] - middle[i]) + Math.abs(first[i + 1] - middle[i + 1]) +
            Math.abs(first[i + 2] - middle[i + 2]) > 24) ++changed;
      }
      backdrop.visible = true;
      follow.checked = wasFollow;
      setFrame(0);
      render();
      const lastCom = frames ? [com[3 * frames - 3], com[3 * frames - 2], com[3 * frames - 1]] : [];
      return {
        frames: frames, parts: parts.length, pixels: first.length / 4,
        creature_pixels: creaturePixels, changed_pixels: changed,
        last_centre_of_mass: lastCom, stop_reason: stopReason, errors: errors || [],
      };
    }

    return {setFrame: setFrame, setPlaying: setPlaying, render: render, selfTest: selfTest,
            destroy: destroy, frames: frames};
  }

  global.EroReplay = {mount: mount, decode: decode, element: element};
})(typeof window !== 'undefined' ? window : this);
