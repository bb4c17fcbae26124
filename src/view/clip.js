// A grasp-harness clip: builds the three.js scene from the embedded data (world z up,
// metres), then plays the recorded frames. The URL fragment picks what is shown first:
// #step=N (the first frame at or after step N), #frame=N, #at=PHASE-start|PHASE-end,
// #at=decided, #candidate=K, #click=K (a click on candidate K's row after the usual opening)
// (and &visual=1 for the visual meshes); without one the clip opens at the decided frame
// (dynamic trials) or at the candidate the culprit names (trials that were not simulated).
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('clip-data').textContent);
  const F = D.frames;
  const nFrames = F.step.length;
  const COLORS = {
    arm: 0xc9ced6, pad: 0x3a7bd5, culprit: 0xd0302a, cylinder: 0xff8c00, table: 0xdcd2bf,
    threshold: 0x7a3db8, touch: 0x1a9f37, rejected: 0xb03a8e, accepted: 0x1a9f37, untried: 0x999999,
  };
  const el = (tag, attrs, text) => {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  };

  // --- renderer, camera, lights -------------------------------------------------------
  const view = document.getElementById('view');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 20);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x888880, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(0.6, -1.0, 2.0);
  scene.add(sun);
  const c0 = D.cylinder_start;
  const bearing = Math.atan2(c0[1], c0[0]);
  const target = new THREE.Vector3(0.65 * c0[0], 0.65 * c0[1], 0.22);
  const side = bearing - 1.25;
  camera.position.set(target.x + 1.5 * Math.cos(side), target.y + 1.5 * Math.sin(side), target.z + 0.6);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  controls.target.copy(target);
  controls.update();

  const pose = (obj, p, o) => {
    obj.position.set(p[o], p[o + 1], p[o + 2]);
    obj.quaternion.set(p[o + 3], p[o + 4], p[o + 5], p[o + 6]).normalize();
  };
  const lambert = (color, extra) => new THREE.MeshLambertMaterial(Object.assign({ color: color }, extra || {}));

  // --- table, cylinder, thresholds ----------------------------------------------------
  const t = D.table;
  const table = new THREE.Mesh(new THREE.BoxGeometry(t[0], t[1], t[4]), lambert(COLORS.table));
  table.position.set(t[2], t[3], -t[4] / 2);
  scene.add(table);
  const grid = new THREE.GridHelper(1.6, 16, 0xb8ae98, 0xc8bea8);
  grid.rotation.x = Math.PI / 2;
  grid.position.set(t[2], t[3], 0.0005);
  scene.add(grid);
  const [radius, height] = D.cylinder;
  const cylGeom = new THREE.CylinderGeometry(radius, radius, height, 48);
  const cylinder = new THREE.Mesh(cylGeom, lambert(COLORS.cylinder));
  scene.add(cylinder);
  pose(cylinder, c0, 0);
  const ghost = new THREE.LineSegments(new THREE.EdgesGeometry(cylGeom, 30),
    new THREE.LineBasicMaterial({ color: 0x666666, transparent: true, opacity: 0.5 }));
  pose(ghost, c0, 0);
  scene.add(ghost);
  const ring = (r, z, color) => {
    const pts = [];
    for (let i = 0; i <= 64; i++) {
      const a = i / 64 * 2 * Math.PI;
      pts.push(new THREE.Vector3(c0[0] + r * Math.cos(a), c0[1] + r * Math.sin(a), z));
    }
    const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: color }));
    scene.add(line);
    return line;
  };
  if (nFrames > 0) {
    ring(radius + D.knock_shift_mm / 1000, 0.001, COLORS.threshold);
    ring(radius * 1.25, c0[2] + height / 2 + D.lift_min_mm / 1000, COLORS.threshold);
  }
  if (D.circle.length) {
    const pts = D.circle.concat([D.circle[0]]).map((p) => new THREE.Vector3(p[0], p[1], p[2]));
    scene.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: 0x8899aa })));
  }

  // --- the robot ----------------------------------------------------------------------
  const shapeMesh = (s, material) => {
    let g;
    if (s.k === 'box') g = new THREE.BoxGeometry(2 * s.h[0], 2 * s.h[1], 2 * s.h[2]);
    else if (s.k === 'ball') g = new THREE.SphereGeometry(s.r, 20, 14);
    else if (s.k === 'cylinder') g = new THREE.CylinderGeometry(s.r, s.r, 2 * s.hh, 24);
    else if (s.k === 'capsule') {
      const a = new THREE.Vector3().fromArray(s.a), b = new THREE.Vector3().fromArray(s.b);
      const len = a.distanceTo(b);
      g = new THREE.CapsuleGeometry(s.r, len, 6, 16);
      const q = new THREE.Quaternion().setFromUnitVectors(new THREE.Vector3(0, 1, 0),
        len > 0 ? b.clone().sub(a).normalize() : new THREE.Vector3(0, 1, 0));
      const m = new THREE.Mesh(g, material);
      m.quaternion.copy(q);
      m.position.copy(a.add(b).multiplyScalar(0.5));
      const holder = new THREE.Group();
      holder.add(m);
      pose(holder, s.p, 0);
      return holder;
    } else {
      g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(s.v, 3));
      g.setIndex(s.i);
      g.computeVertexNormals();
    }
    const mesh = new THREE.Mesh(g, material);
    pose(mesh, s.p, 0);
    return mesh;
  };
  const visualMaterial = lambert(0x9aa0a8);
  const collisionGroups = [], visualGroups = [];
  const links = D.links.map((l) => {
    const group = new THREE.Group();
    const material = lambert(l.pad ? COLORS.pad : COLORS.arm);
    const collision = new THREE.Group(), visual = new THREE.Group();
    l.shapes.forEach((s) => collision.add(shapeMesh(s, material)));
    l.visual.forEach((s) => visual.add(shapeMesh(s, visualMaterial)));
    visual.visible = false;
    group.add(collision);
    group.add(visual);
    collisionGroups.push(collision);
    visualGroups.push(visual);
    group.userData = { material: material, base: l.pad ? COLORS.pad : COLORS.arm };
    scene.add(group);
    return group;
  });
  const setLinks = (flat) => links.forEach((g, i) => pose(g, flat, 7 * i));
  const highlight = (blamed) => links.forEach((g, i) => {
    g.userData.material.color.setHex(blamed.indexOf(i) >= 0 ? COLORS.culprit : g.userData.base);
  });
  const touchDots = [0, 1].map(() => {
    const m = new THREE.Mesh(new THREE.SphereGeometry(0.006, 12, 8), new THREE.MeshBasicMaterial({ color: COLORS.touch }));
    m.visible = false;
    scene.add(m);
    return m;
  });
  const padIndex = D.links.map((l, i) => (l.pad ? i : -1)).filter((i) => i >= 0);

  // --- candidates on the seed's circle ------------------------------------------------
  const candMarks = D.candidates.map((c) => {
    const g = new THREE.Group();
    const col = COLORS[c.status];
    const dot = new THREE.Mesh(new THREE.SphereGeometry(0.008, 12, 8), new THREE.MeshBasicMaterial({ color: col }));
    g.add(dot);
    const tip = new THREE.Vector3(0.05 * c.ee_z[0], 0.05 * c.ee_z[1], 0.05 * c.ee_z[2]);
    g.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), tip]), new THREE.LineBasicMaterial({ color: col })));
    g.position.set(c.tcp[0], c.tcp[1], c.tcp[2]);
    scene.add(g);
    return g;
  });

  // --- the panels ---------------------------------------------------------------------
  const info = document.getElementById('info');
  info.appendChild(el('h1', {}, D.title));
  info.appendChild(el('div', {}, 'scene ' + D.scene + ' \u00b7 ' + D.mode + ' \u00b7 seed ' + D.seed));
  if (D.culprit) info.appendChild(el('div', { class: 'culprit', id: 'culprit' }, D.culprit));
  if (D.links.some((l) => l.visual.length)) {
    const label = el('label', { title: D.visual_note });
    const box = el('input', { type: 'checkbox', id: 'visual' });
    label.appendChild(box);
    label.appendChild(document.createTextNode(' visual meshes (the checks and the physics use the collision shapes)'));
    box.addEventListener('change', () => {
      visualGroups.forEach((g) => (g.visible = box.checked));
      collisionGroups.forEach((g) => (g.visible = !box.checked));
      render();
    });
    info.appendChild(label);
  }
  const replay = el('div', {});
  replay.appendChild(el('code', {}, D.replay));
  info.appendChild(replay);
  const meters = el('table', { id: 'meters' });
  info.appendChild(meters);
  // `when`: where the limit applies (the knock limits only before the fingers close).
  const meterRow = (name, limit, unit, when) => {
    const tr = el('tr');
    tr.appendChild(el('td', {}, name));
    const td = el('td');
    const m = el('span', { class: 'meter' });
    const fill = el('i');
    const mark = el('b');
    m.appendChild(fill);
    m.appendChild(mark);
    td.appendChild(m);
    tr.appendChild(td);
    const val = el('td');
    tr.appendChild(val);
    meters.appendChild(tr);
    const full = 1.5 * limit;
    mark.style.left = (100 * limit / full) + '%';
    return (v, over) => {
      fill.style.width = Math.min(100, 100 * Math.max(0, v) / full) + '%';
      m.className = over ? 'meter over' : 'meter';
      val.textContent = v.toFixed(1) + ' ' + unit + ' (limit ' + limit.toFixed(0) + (when || '') + ')';
    };
  };
  let setShift = null, setTilt = null, setLift = null, padCells = null;
  if (nFrames > 0) {
    setShift = meterRow('shift', D.knock_shift_mm, 'mm', ' before close');
    setTilt = meterRow('tilt', D.knock_tilt_deg, 'deg', ' before close');
    meters.title = 'shift and tilt knock the cylinder only before the fingers close';
    setLift = meterRow('lift', D.lift_min_mm, 'mm');
    const tr = el('tr');
    tr.appendChild(el('td', {}, 'pads'));
    const td = el('td', { colspan: '2' });
    padCells = padIndex.map((i) => {
      const s = el('span', {});
      td.appendChild(s);
      td.appendChild(document.createTextNode(' '));
      return s;
    });
    tr.appendChild(td);
    meters.appendChild(tr);
  }

  const sidePanel = document.getElementById('side');
  sidePanel.appendChild(el('h2', {}, 'Candidates (click: the arm where it failed)'));
  const back = el('button', { id: 'back' }, 'Back to the trial');
  if (nFrames > 0) sidePanel.appendChild(back);
  const candRows = D.candidates.map((c, k) => {
    const row = el('div', { class: 'cand ' + c.status, 'data-index': String(c.index) });
    const what = c.status === 'rejected' ? c.text + ' (' + c.pose + ')' : c.status;
    row.textContent = c.index + ' ' + c.kind + ' \u03b8 ' + c.theta_deg.toFixed(0) + '\u00b0 r ' + c.standoff.toFixed(2) + ': ' + what;
    if (c.links.length) row.addEventListener('click', () => showCandidate(k));
    sidePanel.appendChild(row);
    return row;
  });

  // --- the player ---------------------------------------------------------------------
  const bar = document.getElementById('bar');
  const row = el('div', { class: 'row' });
  const play = el('button', { id: 'play' }, 'Play');
  const scrub = el('input', { id: 'scrub', type: 'range', min: '0', max: String(Math.max(0, nFrames - 1)), value: '0' });
  const time = el('span', { id: 'time' });
  row.appendChild(play);
  row.appendChild(scrub);
  row.appendChild(time);
  bar.appendChild(row);
  const marks = el('div', { id: 'marks' });
  bar.appendChild(marks);
  const phaseColors = { pregrasp: '#9db4d8', approach: '#7fa0cf', close: '#d8b35a', lift: '#6fbf73', hold: '#4f9f53', robust: '#b48bd1' };
  const pct = (f) => (nFrames > 1 ? 100 * f / (nFrames - 1) : 0);
  D.phases.forEach((p) => {
    const s = el('span', { title: p.name }, p.name);
    s.style.left = pct(p.first) + '%';
    s.style.width = (pct(p.last) - pct(p.first)) + '%';
    // The phase's colour in a 6 px strip on top, its name below.
    const c = phaseColors[p.name] || '#ccc';
    s.style.background = 'linear-gradient(' + c + ',' + c + ') top / 100% 6px no-repeat';
    marks.appendChild(s);
  });
  if (nFrames > 0) {
    const d = el('div', { class: 'decided', title: 'outcome decided' });
    d.style.left = pct(D.decided_frame) + '%';
    marks.appendChild(d);
  } else {
    bar.style.display = 'none';
  }

  let frame = 0, playing = false, candidate = -1;
  const render = () => renderer.render(scene, camera);
  const phaseAt = (f) => {
    const p = D.phases.find((x) => f >= x.first && f <= x.last);
    return p ? p.name : '';
  };
  const showFrame = (f) => {
    frame = Math.max(0, Math.min(nFrames - 1, f));
    candidate = -1;
    candRows.forEach((r) => r.classList.remove('sel'));
    candMarks.forEach((m) => (m.visible = false));
    setLinks(F.links[frame]);
    pose(cylinder, F.cylinder[frame], 0);
    highlight(frame >= D.decided_frame ? D.culprit_links : []);
    scrub.value = String(frame);
    const sec = F.step[frame] * D.dt;
    time.textContent = sec.toFixed(3) + ' s \u00b7 ' + phaseAt(frame) + (frame === D.decided_frame ? ' \u00b7 decided' : '');
    const beforeClose = ['pregrasp', 'approach'].indexOf(phaseAt(frame)) >= 0;
    setShift(F.shift[frame], beforeClose && F.shift[frame] > D.knock_shift_mm);
    setTilt(F.tilt[frame], beforeClose && F.tilt[frame] > D.knock_tilt_deg);
    setLift(F.lift[frame], false);
    padIndex.forEach((li, k) => {
      const d = F.pads[frame][k];
      const on = d <= D.contact_mm;
      padCells[k].innerHTML = '';
      padCells[k].appendChild(el('span', { class: on ? 'dot on' : 'dot' }));
      padCells[k].appendChild(document.createTextNode(D.links[li].name + ' ' + d.toFixed(1) + ' mm'));
      touchDots[k].visible = on;
      if (on) touchDots[k].position.copy(links[li].position);
    });
    document.body.dataset.frame = String(frame);
    document.body.dataset.step = String(F.step[frame]);
    render();
  };
  const showCandidate = (k) => {
    const c = D.candidates[k];
    playing = false;
    play.textContent = 'Play';
    candidate = k;
    candRows.forEach((r, i) => r.classList.toggle('sel', i === k));
    candMarks.forEach((m) => (m.visible = true));
    setLinks(c.links);
    pose(cylinder, c0, 0);
    highlight(c.culprit_links);
    touchDots.forEach((d) => (d.visible = false));
    time.textContent = 'candidate ' + c.index;
    document.body.dataset.candidate = String(c.index);
    render();
  };
  back.addEventListener('click', () => {
    delete document.body.dataset.candidate;
    showFrame(frame);
  });
  scrub.addEventListener('input', () => showFrame(parseInt(scrub.value, 10)));
  let last = 0;
  const tick = (now) => {
    if (!playing) return;
    if (now - last > 1000 / 60) {
      last = now;
      if (frame >= nFrames - 1) {
        playing = false;
        play.textContent = 'Play';
        return;
      }
      showFrame(frame + 1);
    }
    requestAnimationFrame(tick);
  };
  play.addEventListener('click', () => {
    if (candidate >= 0) showFrame(frame);
    playing = !playing;
    play.textContent = playing ? 'Pause' : 'Play';
    if (playing) {
      if (frame >= nFrames - 1) showFrame(0);
      requestAnimationFrame(tick);
    }
  });
  const resize = () => {
    const w = view.clientWidth || window.innerWidth, h = view.clientHeight || window.innerHeight;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  };
  window.addEventListener('resize', resize);
  controls.addEventListener('change', render);

  // --- what opens first ---------------------------------------------------------------
  const frameAtStep = (s) => {
    const i = F.step.findIndex((x) => x >= s);
    return i < 0 ? nFrames - 1 : i;
  };
  const opening = () => {
    const h = new URLSearchParams(location.hash.slice(1));
    if (h.has('click')) {
      // A click on candidate K's row, as a user makes it (what the tests open).
      const row = candRows.find((r) => r.dataset.index === h.get('click'));
      if (row) return () => { opening0(h)(); row.click(); };
    }
    return opening0(h);
  };
  const opening0 = (h) => {
    if (h.has('candidate')) {
      const k = D.candidates.findIndex((c) => String(c.index) === h.get('candidate'));
      if (k >= 0 && D.candidates[k].links.length) return () => showCandidate(k);
    }
    if (nFrames > 0) {
      if (h.has('step')) return () => showFrame(frameAtStep(parseInt(h.get('step'), 10)));
      if (h.has('frame')) return () => showFrame(parseInt(h.get('frame'), 10));
      const at = h.get('at') || 'decided';
      const m = /^(\w+)-(start|end)$/.exec(at);
      const p = m && D.phases.find((x) => x.name === m[1]);
      if (p) return () => showFrame(m[2] === 'start' ? p.first : p.last);
      return () => showFrame(D.decided_frame);
    }
    const key = (D.culprit || '').split(/\s+/).slice(0, 2).join(' ');
    let k = D.candidates.findIndex((c) => c.status === 'rejected' && c.text.split(/\s+/).slice(0, 2).join(' ') === key && key !== '');
    if (k < 0) k = D.candidates.findIndex((c) => c.status === 'accepted');
    if (k < 0) k = D.candidates.findIndex((c) => c.links.length);
    if (k >= 0) return () => showCandidate(k);
    return () => { setLinks(D.home); render(); };
  };
  resize();
  const visualBox = document.getElementById('visual');
  if (visualBox && new URLSearchParams(location.hash.slice(1)).get('visual') === '1') {
    visualBox.checked = true;
    visualBox.dispatchEvent(new Event('change'));
  }
  opening()();
  const errors = document.getElementById('errors');
  errors.textContent = window.clipErrors.join('\n');
  document.body.dataset.errors = String(window.clipErrors.length);
  document.body.dataset.status = 'ready';
})();
