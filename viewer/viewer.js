// The page of `mpm view`: draws the frames that mpm computed in C++ (src/io/viewer.cpp).
// Nothing here computes kinematics: every point comes from the scene JSON, and between two
// frames (1/rate apart) the page interpolates linearly.
(function () {
  'use strict';

  var scene = JSON.parse(document.getElementById('mpm-scene').textContent);
  var frames = scene.frames;
  var knots = scene.knots;
  var dim = scene.dimensions;
  var summary = scene.summary;
  var T = frames[frames.length - 1].t;

  // ---- time -> frame interpolation ------------------------------------------------------------
  function clampTime(t) {
    t = Number(t);
    if (!isFinite(t)) return 0;
    return Math.min(Math.max(t, 0), T);
  }
  // Index i with frames[i].t <= t < frames[i+1].t (the last pair for t = T), and the fraction.
  function locate(t) {
    var lo = 0, hi = frames.length - 1;
    if (t >= frames[hi].t) return { i: Math.max(hi - 1, 0), s: hi > 0 ? 1 : 0 };
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (frames[mid].t <= t) lo = mid; else hi = mid;
    }
    var dt = frames[hi].t - frames[lo].t;
    return { i: lo, s: dt > 0 ? (t - frames[lo].t) / dt : 0 };
  }
  function lerp(a, b, s) {
    if (s === 0) return a.slice();
    if (s === 1) return b.slice();
    return [a[0] + (b[0] - a[0]) * s, a[1] + (b[1] - a[1]) * s, a[2] + (b[2] - a[2]) * s];
  }
  function lerpNumber(a, b, s) { return s === 0 ? a : s === 1 ? b : a + (b - a) * s; }
  function frameAt(t) {
    var loc = locate(clampTime(t));
    var a = frames[loc.i], b = frames[Math.min(loc.i + 1, frames.length - 1)], s = loc.s;
    var f = { t: clampTime(t) };
    ['P', 'ground', 'axle', 'wheelL', 'wheelR', 'cart', 'castor', 'B'].forEach(function (k) {
      f[k] = lerp(a[k], b[k], s);
    });
    ['A', 'elbow', 'C'].forEach(function (k) {
      f[k] = [0, 1, 2].map(function (i) { return lerp(a[k][i], b[k][i], s); });
    });
    f.rods = [0, 1, 2].map(function (i) {
      return [0, 1, 2, 3].map(function (j) { return lerp(a.rods[i][j], b.rods[i][j], s); });
    });
    f.heading = lerpNumber(a.heading, b.heading, s);
    f.q = a.q.map(function (v, j) { return lerpNumber(v, b.q[j], s); });
    return f;
  }
  // Knot whose interval contains t (the last knot at t = T).
  function knotAt(t) {
    var k = 0;
    for (var i = 0; i < knots.length; ++i) if (knots[i].t <= t + 1e-12) k = i;
    return knots[k];
  }

  // ---- the page's state, readable by tests ---------------------------------------------------
  var state = { t: 0, playing: false, speed: 1 };
  var api = {
    duration: T,
    rate: scene.rate,
    frameCount: frames.length,
    knots: knots,
    summary: summary,
    platformAt: function (t) { return frameAt(t).P; },
    frameAt: frameAt,
    time: function () { return state.t; },
    setTime: function (t) { state.t = clampTime(t); update(); },
    play: function () { setPlaying(true); },
    pause: function () { setPlaying(false); },
    isPlaying: function () { return state.playing; },
    setSpeed: function (s) { s = Number(s); if (s > 0 && isFinite(s)) state.speed = s; },
    rendered: 0
  };
  window.mpmViewer = api;

  // ---- summary panel ----------------------------------------------------------------------------
  function text(el, s) { el.textContent = s; return el; }
  function div(parent, s, cls) {
    var d = document.createElement('div');
    if (cls) d.className = cls;
    parent.appendChild(text(d, s));
    return d;
  }
  function fmt(v, digits) { return v === null || v === undefined ? 'n/a' : Number(v).toPrecision(digits || 4); }
  (function fillSummary() {
    var el = document.getElementById('summary');
    var src = summary.source ? summary.source + ' — ' : '';
    div(el, src + 'status ' + summary.status + ', ' + summary.solver + ', ' + summary.discretisation +
        ', N = ' + (knots.length - 1) + ', robot ' + (summary.robot || '?'),
        summary.status === 'converged' ? '' : 'bad');
    div(el, 'duration ' + fmt(summary.duration) + ' s, energy ' + fmt(summary.energy) +
        ', objective ' + fmt(summary.objective_total));
    var viol = Number(summary.max_violation);
    div(el, 'max violation ' + fmt(summary.max_violation, 3) +
        (summary.worst_violation ? ' (' + summary.worst_violation + ')' : ''),
        viol > summary.tolerance ? 'bad' : '');
    var b = summary.binding.map(function (x) { return x.name + ' (' + x.knots + ')'; }).join(', ');
    div(el, 'binding: ' + (b || 'none'));
    div(el, 'knots with a limit active: ' + summary.knots_active + ', violated: ' + summary.knots_violated);
    var w = document.getElementById('warnings');
    (scene.warnings || []).forEach(function (m) { div(w, 'warning: ' + m); });
  })();

  // ---- controls -----------------------------------------------------------------------------------
  var slider = document.getElementById('slider');
  var playButton = document.getElementById('play');
  var speedSelect = document.getElementById('speed');
  slider.max = String(T);
  slider.addEventListener('input', function () { state.t = clampTime(slider.value); update(); });
  playButton.addEventListener('click', function () { setPlaying(!state.playing); });
  speedSelect.addEventListener('change', function () { api.setSpeed(speedSelect.value); });
  document.addEventListener('keydown', function (e) {
    if (e.code === 'Space' && e.target === document.body) { setPlaying(!state.playing); e.preventDefault(); }
  });
  function setPlaying(on) {
    state.playing = !!on;
    if (state.playing && state.t >= T) state.t = 0;
    playButton.textContent = state.playing ? 'Pause' : 'Play';
    lastTick = null;
  }
  (function drawTicks() {
    var ticks = document.getElementById('ticks');
    knots.forEach(function (k) {
      var d = document.createElement('div');
      d.className = 'tick' + (k.violated.length ? ' violated' : k.active.length ? ' active' : '');
      d.style.left = (T > 0 ? 100 * k.t / T : 0) + '%';
      d.title = 'knot ' + k.index + ' at t = ' + k.t.toFixed(4) + ' s' +
          (k.active.length ? '\nactive: ' + k.active.join(', ') : '') +
          (k.violated.length ? '\nviolated: ' + k.violated.join(', ') : '');
      ticks.appendChild(d);
    });
  })();

  // ---- the readout (DOM), updated before any drawing so it holds even without WebGL ------------
  var timeEl = document.getElementById('time');
  var platformEl = document.getElementById('platform-world');
  var jointsEl = document.getElementById('joints');
  var knotEl = document.getElementById('knot-info');
  function updateReadout(f) {
    timeEl.textContent = f.t.toFixed(4);
    timeEl.dataset.t = String(f.t);
    platformEl.textContent = f.P.map(function (v) { return v.toFixed(6); }).join(', ') + ' m';
    platformEl.dataset.x = String(f.P[0]);
    platformEl.dataset.y = String(f.P[1]);
    platformEl.dataset.z = String(f.P[2]);
    jointsEl.textContent = f.q.map(function (v) { return v.toFixed(4); }).join(', ');
    var k = knotAt(f.t);
    var parts = ['#' + k.index + ' (t = ' + k.t.toFixed(4) + ' s)'];
    if (k.active.length) parts.push('active: ' + k.active.join(', '));
    if (k.violated.length) parts.push('violated: ' + k.violated.join(', '));
    if (!k.active.length && !k.violated.length) parts.push('no limit active');
    knotEl.textContent = parts.join('; ');
    knotEl.className = k.violated.length ? 'violated' : k.active.length ? 'active' : '';
  }

  // ---- 3D scene ---------------------------------------------------------------------------------
  var renderer = null, camera = null, world = null, controls = null, robot = null;

  function v3(p) { return new THREE.Vector3(p[0], p[1], p[2]); }
  var yAxis = new THREE.Vector3(0, 1, 0);
  // A unit cylinder (axis y, height 1) stretched between two points.
  function placeBetween(mesh, p, q) {
    var a = v3(p), b = v3(q);
    var d = new THREE.Vector3().subVectors(b, a);
    var len = d.length();
    mesh.position.copy(a).addScaledVector(d, 0.5);
    if (len > 0) mesh.quaternion.setFromUnitVectors(yAxis, d.multiplyScalar(1 / len));
    mesh.scale.set(1, Math.max(len, 1e-9), 1);
  }
  function material(color, opts) {
    var o = { color: color, roughness: 0.6, metalness: 0.1 };
    for (var k in opts || {}) o[k] = opts[k];
    return new THREE.MeshStandardMaterial(o);
  }
  function rod(radius, mat) {
    var m = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, 1, 12), mat);
    world.add(m);
    return m;
  }
  function ball(radius, mat) {
    var m = new THREE.Mesh(new THREE.SphereGeometry(radius, 16, 12), mat);
    world.add(m);
    return m;
  }
  function polyline(points, color, width) {
    var g = new THREE.BufferGeometry();
    var arr = new Float32Array(points.length * 3);
    points.forEach(function (p, i) { arr[3 * i] = p[0]; arr[3 * i + 1] = p[1]; arr[3 * i + 2] = p[2]; });
    g.setAttribute('position', new THREE.BufferAttribute(arr, 3));
    var l = new THREE.Line(g, new THREE.LineBasicMaterial({ color: color, linewidth: width || 1 }));
    world.add(l);
    return l;
  }

  function buildWheel(mat, spokeMat) {
    var group = new THREE.Group();   // at the wheel centre, turned with the heading
    var spin = new THREE.Group();    // turned about the axle (local y) by the wheel angle
    var r = dim.wheel_radius, w = dim.wheel_width;
    spin.add(new THREE.Mesh(new THREE.CylinderGeometry(r, r, w, 32), mat));
    for (var k = 0; k < 3; ++k) {
      var s = new THREE.Mesh(new THREE.BoxGeometry(1.9 * r, w * 1.08, 0.012), spokeMat);
      s.rotation.y = k * Math.PI / 3;
      spin.add(s);
    }
    group.add(spin);
    world.add(group);
    return { group: group, spin: spin };
  }

  function buildRobot() {
    var r = {};
    var cartMat = material(0x8d99ae), wheelMat = material(0x2b2d42), spokeMat = material(0xedf2f4);
    var lowerMat = material(0xd35400), upperMat = material(0x34495e), jointMat = material(0x7f8c8d);
    var platMat = material(0x16a085, { side: THREE.DoubleSide, transparent: true, opacity: 0.55 });
    var platEdge = material(0x117a65);
    r.cart = new THREE.Mesh(new THREE.BoxGeometry(dim.cart_length, dim.cart_width, dim.cart_height), cartMat);
    world.add(r.cart);
    r.castor = ball(dim.castor_radius, wheelMat);
    r.wheelL = buildWheel(wheelMat, spokeMat);
    r.wheelR = buildWheel(wheelMat, spokeMat);
    r.axle = rod(0.008, jointMat);
    // The Delta's base plate (radius e) and moving platform (radius u), both horizontal.
    r.basePlate = new THREE.Mesh(new THREE.CylinderGeometry(dim.e * 1.15, dim.e * 1.15, 0.008, 40), material(0xbdc3c7, { transparent: true, opacity: 0.7 }));
    r.basePlate.rotation.x = Math.PI / 2;
    world.add(r.basePlate);
    r.platform = new THREE.Mesh(new THREE.CylinderGeometry(dim.u * 1.2, dim.u * 1.2, 0.008, 40), platMat);
    r.platform.rotation.x = Math.PI / 2;
    world.add(r.platform);
    r.tool = ball(0.012, material(0xe74c3c));
    r.limbs = [0, 1, 2].map(function () {
      var l = {};
      l.lower = rod(0.008, lowerMat);                                // A_i -> B_i (actuated, length b)
      l.rods = [rod(0.004, upperMat), rod(0.004, upperMat)];         // parallelogram, length a
      l.elbowBar = rod(0.004, upperMat);
      l.wristBar = rod(0.004, upperMat);
      l.spoke = rod(0.005, platEdge);                                // P -> C_i on the platform
      l.shoulder = ball(0.013, jointMat);
      l.elbow = ball(0.009, jointMat);
      return l;
    });
    return r;
  }

  function drawRobot(f) {
    var r = robot;
    r.cart.position.copy(v3(f.cart));
    r.cart.rotation.set(0, 0, f.heading);
    r.castor.position.copy(v3(f.castor));
    [[r.wheelL, f.wheelL, f.q[0]], [r.wheelR, f.wheelR, f.q[1]]].forEach(function (w) {
      w[0].group.position.copy(v3(w[1]));
      w[0].group.rotation.set(0, 0, f.heading);
      w[0].spin.rotation.set(0, w[2], 0);
    });
    placeBetween(r.axle, f.wheelL, f.wheelR);
    r.basePlate.position.copy(v3(f.B));
    r.platform.position.copy(v3(f.P));
    r.tool.position.copy(v3(f.P));
    for (var i = 0; i < 3; ++i) {
      var l = r.limbs[i], rods = f.rods[i];
      placeBetween(l.lower, f.A[i], f.elbow[i]);
      placeBetween(l.rods[0], rods[0], rods[2]);
      placeBetween(l.rods[1], rods[1], rods[3]);
      placeBetween(l.elbowBar, rods[0], rods[1]);
      placeBetween(l.wristBar, rods[2], rods[3]);
      placeBetween(l.spoke, f.P, f.C[i]);
      l.shoulder.position.copy(v3(f.A[i]));
      l.elbow.position.copy(v3(f.elbow[i]));
    }
  }

  function buildWorld() {
    var view = document.getElementById('view');
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setSize(window.innerWidth, window.innerHeight);
    view.appendChild(renderer.domElement);
    world = new THREE.Scene();
    world.background = new THREE.Color(0xf4f5f7);
    world.add(new THREE.HemisphereLight(0xffffff, 0x888888, 0.9));
    var sun = new THREE.DirectionalLight(0xffffff, 0.6);
    sun.position.set(2, -3, 5);
    world.add(sun);

    // Bounds of everything that moves, to size the floor and frame the camera.
    var box = new THREE.Box3();
    frames.forEach(function (f) {
      ['P', 'wheelL', 'wheelR', 'castor'].forEach(function (k) { box.expandByPoint(v3(f[k])); });
    });
    box.expandByPoint(new THREE.Vector3(box.min.x, box.min.y, 0));
    var centre = box.getCenter(new THREE.Vector3());
    var size = box.getSize(new THREE.Vector3());
    var radius = Math.max(size.length() / 2, 0.45);

    var extent = Math.ceil(2 * radius + 1);
    var grid = new THREE.GridHelper(extent, extent * 10, 0xb0b4ba, 0xdadde1);
    grid.rotation.x = Math.PI / 2;  // GridHelper lies in x-z; the world is z-up
    grid.position.set(Math.round(centre.x * 10) / 10, Math.round(centre.y * 10) / 10, 0);
    world.add(grid);
    world.add(new THREE.AxesHelper(0.15));

    // Paths: the end-effector P and the base M on the floor; knots marked on the EE path.
    polyline(frames.map(function (f) { return f.P; }), 0x1f77b4, 2);
    polyline(frames.map(function (f) { return [f.ground[0], f.ground[1], 0.001]; }), 0x2ca02c, 2);
    var plain = material(0x9aa0a6), active = material(0xff9800, { emissive: 0x552200 }),
        violated = material(0xe0002a, { emissive: 0x550000 });
    knots.forEach(function (k) {
      var bad = k.violated.length > 0, act = k.active.length > 0;
      var m = ball(bad || act ? 0.007 : 0.005, bad ? violated : act ? active : plain);
      m.position.copy(v3(k.P));
      if (bad || act) {
        var g = ball(0.008, bad ? violated : active);
        g.position.set(k.ground[0], k.ground[1], 0.002);
      }
    });

    robot = buildRobot();

    camera = new THREE.PerspectiveCamera(45, window.innerWidth / window.innerHeight, 0.01, 100);
    camera.up.set(0, 0, 1);
    var dir = new THREE.Vector3(-0.9, -1.6, 1.1).normalize();
    camera.position.copy(centre).addScaledVector(dir, 3.2 * radius);
    camera.lookAt(centre);
    if (THREE.OrbitControls) {
      controls = new THREE.OrbitControls(camera, renderer.domElement);
      controls.target.copy(centre);
      controls.update();
    }
    window.addEventListener('resize', function () {
      camera.aspect = window.innerWidth / window.innerHeight;
      camera.updateProjectionMatrix();
      renderer.setSize(window.innerWidth, window.innerHeight);
    });
  }

  function update() {
    var f = frameAt(state.t);
    slider.value = String(state.t);
    updateReadout(f);
    if (robot) drawRobot(f);
  }
  function render() {
    if (!renderer) return;
    renderer.render(world, camera);
    api.rendered += 1;
  }

  // ---- URL: #t=0.5 shows that time (paused); &speed=2 and &play=1 too ----------------------------
  function applyHash() {
    var h = (location.hash || '').replace(/^#/, '');
    var params = {};
    h.split('&').forEach(function (kv) {
      var i = kv.indexOf('=');
      if (i > 0) params[decodeURIComponent(kv.slice(0, i))] = decodeURIComponent(kv.slice(i + 1));
    });
    if (params.speed !== undefined) api.setSpeed(params.speed);
    if (params.t !== undefined) { state.t = clampTime(params.t); setPlaying(false); }
    if (params.play === '1') setPlaying(true);
    update();
    render();
  }
  window.addEventListener('hashchange', applyHash);

  var lastTick = null;
  function tick(now) {
    if (state.playing) {
      if (lastTick !== null) {
        state.t += (now - lastTick) / 1000 * state.speed;
        if (state.t >= T) state.t = 0;  // loop
      }
      lastTick = now;
      update();
    }
    if (controls) controls.update();
    render();
    requestAnimationFrame(tick);
  }

  update();            // the readout first: it must hold even if WebGL is unavailable
  try {
    buildWorld();
  } catch (e) {        // reported in #errors; the readout and controls still work
    console.error('3D view unavailable: ' + (e && e.message ? e.message : e));
    renderer = null;
    robot = null;
  }
  applyHash();
  document.getElementById('status').textContent = 'ready';
  requestAnimationFrame(tick);
})();
