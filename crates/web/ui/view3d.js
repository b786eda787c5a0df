// The 3D view: the Hexaglide drawn from GET /api/machine (rails along X, sliders, arms,
// platform, tool), moved by the status messages' `points`, the program's toolpath (feeds solid,
// rapids dashed) and the executed trail. Base frame: X along the rails, Z normal to the rail
// plane, the platform hangs at negative Z; the camera's up is +Z. Units: mm.

const TRAIL_MAX = 20000; // points kept in the executed trail

/** True when WebGL runs on the CPU. */
function isSoftwareGL() {
  try {
    const gl = document.createElement('canvas').getContext('webgl2') || document.createElement('canvas').getContext('webgl');
    if (!gl) return false;
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    const name = ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER);
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return /swiftshader|llvmpipe|softpipe|software/i.test(String(name));
  } catch {
    return false;
  }
}

export function createView(container, THREE, OrbitControls) {
  // Without a GPU (SwiftShader, llvmpipe) every frame costs the CPU the machine's other work
  // needs, and the DRO's latency with it: no antialiasing and at most 12 frames/s there.
  const software = isSoftwareGL();
  const frameMs = software ? 80 : 33;
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: !software, powerPreference: 'low-power' });
  } catch (e) {
    throw new Error('WebGL is not available in this browser (' + e.message + ')');
  }
  renderer.setPixelRatio(software ? 1 : Math.min(window.devicePixelRatio || 1, 2));
  container.dataset.gl = software ? 'software' : 'gpu';
  renderer.setClearColor(0x0b0d10, 1);
  container.appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(38, 1, 5, 60000);
  camera.up.set(0, 0, 1);
  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = false;
  controls.screenSpacePanning = true;

  scene.add(new THREE.HemisphereLight(0xdde6f0, 0x202428, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 2.0);
  sun.position.set(1500, -2500, 3000);
  scene.add(sun);
  const fill = new THREE.DirectionalLight(0x9fb6ff, 0.6);
  fill.position.set(-2000, 2000, -1000);
  scene.add(fill);

  const axes = new THREE.AxesHelper(250);
  scene.add(axes);

  const machineGroup = new THREE.Group();
  scene.add(machineGroup);
  const pathGroup = new THREE.Group();
  scene.add(pathGroup);

  // Executed trail: a preallocated line, shifted by half when full.
  const trailPos = new Float32Array(TRAIL_MAX * 3);
  const trailGeom = new THREE.BufferGeometry();
  trailGeom.setAttribute('position', new THREE.BufferAttribute(trailPos, 3));
  trailGeom.setDrawRange(0, 0);
  // Toolpath and trail are drawn over the machine (no depth test), as in CAM viewers: the
  // tool works under the platform, which would hide them.
  const trail = new THREE.Line(trailGeom, new THREE.LineBasicMaterial({ color: 0xff4fd8, depthTest: false, transparent: true }));
  trail.frustumCulled = false;
  trail.renderOrder = 11;
  scene.add(trail);
  let trailN = 0;
  let cameraSet = false;

  let m = null; // the machine parts
  let dirty = true;
  let lastRender = 0;
  let rendered = false;
  const stats = { frames: 0, ms: 0 };
  window.hexaglideRender = stats;
  let home = { target: new THREE.Vector3(0, 0, -350), pos: new THREE.Vector3(2000, -2700, 800) };

  controls.addEventListener('change', () => { dirty = true; });

  function resize() {
    const w = Math.max(50, container.clientWidth);
    const h = Math.max(50, container.clientHeight);
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = '100%';
    renderer.domElement.style.height = '100%';
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    dirty = true;
  }
  new ResizeObserver(resize).observe(container);
  resize();

  function frame(now) {
    requestAnimationFrame(frame);
    if (!dirty || now - lastRender < frameMs) return;
    dirty = false;
    lastRender = now;
    const t = performance.now();
    renderer.render(scene, camera);
    stats.frames++;
    stats.ms += performance.now() - t;
    if (m && !rendered) {
      rendered = true;
      container.dataset.rendered = '1';
    }
  }
  requestAnimationFrame(frame);

  const v3 = (p) => new THREE.Vector3(p[0], p[1], p[2]);
  const Y_AXIS = new THREE.Vector3(0, 1, 0);

  // A unit cylinder along Y, placed between two points.
  function placeRod(mesh, a, b) {
    const d = new THREE.Vector3().subVectors(b, a);
    const len = d.length();
    if (len < 1e-9) { mesh.visible = false; return; }
    mesh.visible = true;
    mesh.position.copy(a).addScaledVector(d, 0.5);
    mesh.quaternion.setFromUnitVectors(Y_AXIS, d.multiplyScalar(1 / len));
    mesh.scale.set(1, len, 1);
  }

  function dispose(group) {
    for (const c of [...group.children]) {
      group.remove(c);
      c.traverse((o) => {
        if (o.geometry) o.geometry.dispose();
        if (o.material) o.material.dispose();
      });
    }
  }

  function setMachine(mach) {
    dispose(machineGroup);
    const arms = mach.arms || [];
    const n = arms.length;
    let rails = mach.rails;
    if (!rails || !rails.length) {
      // Group arms by the rail line (y, z of S) when the server does not say.
      const byLine = new Map();
      arms.forEach((a, i) => {
        const k = `${a.s[1].toFixed(3)},${a.s[2].toFixed(3)}`;
        if (!byLine.has(k)) byLine.set(k, []);
        byLine.get(k).push(i);
      });
      rails = [...byLine.values()];
    }
    const railMat = new THREE.MeshStandardMaterial({ color: 0x6d7883, metalness: 0.6, roughness: 0.45 });
    const stopMat = new THREE.MeshStandardMaterial({ color: 0x9a3b3b, metalness: 0.2, roughness: 0.6 });
    let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
    for (const r of rails) {
      const s0 = arms[r[0]].s;
      let lo = Infinity, hi = -Infinity;
      for (const i of r) {
        const a = arms[i];
        const t = a.travel || [-1000, 1000];
        lo = Math.min(lo, a.s[0] + t[0]);
        hi = Math.max(hi, a.s[0] + t[1]);
      }
      const len = hi - lo;
      const rail = new THREE.Mesh(new THREE.BoxGeometry(len, 36, 22), railMat);
      rail.position.set((lo + hi) / 2, s0[1], s0[2] + 30);
      machineGroup.add(rail);
      for (const x of [lo, hi]) {
        const stop = new THREE.Mesh(new THREE.BoxGeometry(16, 60, 50), stopMat);
        stop.position.set(x, s0[1], s0[2] + 30);
        machineGroup.add(stop);
      }
      xmin = Math.min(xmin, lo); xmax = Math.max(xmax, hi);
      ymin = Math.min(ymin, s0[1]); ymax = Math.max(ymax, s0[1]);
    }

    // Which arm is first / second on its rail: two colours of slider.
    const second = new Set(rails.map((r) => r[1]));
    const sliders = [], rods = [], balls = [], sballs = [];
    const sliderMats = [
      new THREE.MeshStandardMaterial({ color: 0x3a8ee6, metalness: 0.3, roughness: 0.5 }),
      new THREE.MeshStandardMaterial({ color: 0x3fbf6f, metalness: 0.3, roughness: 0.5 }),
    ];
    const armMat = new THREE.MeshStandardMaterial({ color: 0xc9d1da, metalness: 0.7, roughness: 0.3 });
    const jointMat = new THREE.MeshStandardMaterial({ color: 0xe0b23a, metalness: 0.4, roughness: 0.4 });
    const rodGeom = new THREE.CylinderGeometry(9, 9, 1, 12);
    const ballGeom = new THREE.SphereGeometry(16, 14, 10);
    for (let i = 0; i < n; i++) {
      const s = new THREE.Mesh(new THREE.BoxGeometry(110, 80, 44), sliderMats[second.has(i) ? 1 : 0]);
      machineGroup.add(s);
      sliders.push(s);
      const rod = new THREE.Mesh(rodGeom, armMat);
      machineGroup.add(rod);
      rods.push(rod);
      const b = new THREE.Mesh(ballGeom, jointMat);
      machineGroup.add(b);
      balls.push(b);
      const sb = new THREE.Mesh(ballGeom, jointMat);
      machineGroup.add(sb);
      sballs.push(sb);
    }

    // Platform: a fan around the centroid through the joints in their angular order (platform frame).
    const order = arms.map((a, i) => [Math.atan2(a.b[1], a.b[0]), i]).sort((p, q) => p[0] - q[0]).map((p) => p[1]);
    const platPos = new Float32Array((n + 1) * 3);
    const platGeom = new THREE.BufferGeometry();
    platGeom.setAttribute('position', new THREE.BufferAttribute(platPos, 3));
    const idx = [];
    for (let k = 0; k < n; k++) idx.push(0, 1 + k, 1 + ((k + 1) % n));
    platGeom.setIndex(idx);
    const plate = new THREE.Mesh(platGeom, new THREE.MeshStandardMaterial({
      color: 0x8895a7, metalness: 0.5, roughness: 0.5, side: THREE.DoubleSide, transparent: true, opacity: 0.7,
    }));
    plate.frustumCulled = false;
    machineGroup.add(plate);
    const outlinePos = new Float32Array(n * 3);
    const outlineGeom = new THREE.BufferGeometry();
    outlineGeom.setAttribute('position', new THREE.BufferAttribute(outlinePos, 3));
    const outline = new THREE.LineLoop(outlineGeom, new THREE.LineBasicMaterial({ color: 0xdde6f0 }));
    outline.frustumCulled = false;
    machineGroup.add(outline);

    const spindle = new THREE.Mesh(new THREE.CylinderGeometry(22, 22, 1, 20),
      new THREE.MeshStandardMaterial({ color: 0x9aa5b1, metalness: 0.8, roughness: 0.25 }));
    machineGroup.add(spindle);
    const toolGeom = new THREE.BufferGeometry();
    const toolPos = new Float32Array(6);
    toolGeom.setAttribute('position', new THREE.BufferAttribute(toolPos, 3));
    const toolLine = new THREE.Line(toolGeom, new THREE.LineBasicMaterial({ color: 0xffe066 }));
    toolLine.frustumCulled = false;
    machineGroup.add(toolLine);
    const tip = new THREE.Mesh(new THREE.SphereGeometry(7, 12, 8), new THREE.MeshBasicMaterial({ color: 0xff3b3b, depthTest: false, transparent: true }));
    tip.renderOrder = 12;
    machineGroup.add(tip);

    m = { n, sliders, rods, balls, sballs, order, platPos, platGeom, outlinePos, outlineGeom, spindle, toolPos, toolGeom, tip };

    // Grid under the work zone, in the XY plane.
    const ht = mach.home_tcp || [0, 0, -600];
    const grid = new THREE.GridHelper(3000, 30, 0x3b444e, 0x23292f);
    grid.rotation.x = Math.PI / 2;
    grid.position.set(0, (ymin + ymax) / 2, ht[2] - 250);
    machineGroup.add(grid);

    // Camera: the whole machine from the front-right, above the rail plane's edge.
    const cx = Number.isFinite(xmin) ? (xmin + xmax) / 2 : 0;
    const cy = Number.isFinite(ymin) ? (ymin + ymax) / 2 : 0;
    const spanX = Number.isFinite(xmin) ? xmax - xmin : 2600;
    const target = new THREE.Vector3(cx, cy, ht[2] / 2);
    const dist = Math.max(1200, spanX * 1.12);
    const dir = new THREE.Vector3(0.38, -0.85, 0.36).normalize();
    home = { target, pos: target.clone().addScaledVector(dir, dist) };
    if (!cameraSet) resetCamera(); // a machine sent again (reconnection) keeps the operator's view
    cameraSet = true;

    // Home pose until the first status arrives: sliders at S + q_home.
    if (mach.home_joints) {
      const s = arms.map((a, i) => [a.s[0] + mach.home_joints[i], a.s[1], a.s[2]]);
      for (let i = 0; i < n; i++) m.sliders[i].position.set(s[i][0], s[i][1], s[i][2]);
    }
    dirty = true;
  }

  function resetCamera() {
    camera.position.copy(home.pos);
    controls.target.copy(home.target);
    camera.near = 5;
    camera.far = 60000;
    camera.updateProjectionMatrix();
    controls.update();
    dirty = true;
  }

  function setPoints(pts) {
    if (!m || !pts || !pts.sliders || !pts.platform) return;
    const n = Math.min(m.n, pts.sliders.length, pts.platform.length);
    let cx = 0, cy = 0, cz = 0;
    for (let i = 0; i < n; i++) {
      const a = v3(pts.sliders[i]);
      const b = v3(pts.platform[i]);
      m.sliders[i].position.copy(a);
      m.sballs[i].position.copy(a);
      m.balls[i].position.copy(b);
      placeRod(m.rods[i], a, b);
      cx += b.x; cy += b.y; cz += b.z;
    }
    m.platPos[0] = cx / n; m.platPos[1] = cy / n; m.platPos[2] = cz / n;
    m.order.forEach((i, k) => {
      const p = pts.platform[i];
      m.platPos.set(p, 3 + 3 * k);
      m.outlinePos.set(p, 3 * k);
    });
    m.platGeom.attributes.position.needsUpdate = true;
    m.platGeom.computeVertexNormals();
    m.outlineGeom.attributes.position.needsUpdate = true;
    if (pts.origin && pts.tool) {
      const o = v3(pts.origin), t = v3(pts.tool);
      // Spindle body over the first 60 % from the platform origin, then the tool line to the tip.
      placeRod(m.spindle, o, o.clone().lerp(t, 0.6));
      m.toolPos.set(pts.origin, 0);
      m.toolPos.set(pts.tool, 3);
      m.toolGeom.attributes.position.needsUpdate = true;
      m.tip.position.copy(t);
      addTrail(pts.tool);
    }
    dirty = true;
  }

  let trailOn = false;
  function addTrail(p) {
    if (!trailOn) return;
    if (trailN > 0) {
      const j = 3 * (trailN - 1);
      const dx = p[0] - trailPos[j], dy = p[1] - trailPos[j + 1], dz = p[2] - trailPos[j + 2];
      if (dx * dx + dy * dy + dz * dz < 0.05 * 0.05) return;
    }
    if (trailN >= TRAIL_MAX) {
      const keep = TRAIL_MAX / 2;
      trailPos.copyWithin(0, 3 * (TRAIL_MAX - keep), 3 * TRAIL_MAX);
      trailN = keep;
    }
    trailPos.set(p, 3 * trailN);
    trailN++;
    trailGeom.setDrawRange(0, trailN);
    trailGeom.attributes.position.needsUpdate = true;
  }

  function clearTrail() {
    trailN = 0;
    trailGeom.setDrawRange(0, 0);
    dirty = true;
  }

  /** Record the trail only while a job moves the machine. */
  function setTrailRecording(on) { trailOn = on; }

  function setProgram(prog) {
    dispose(pathGroup);
    if (!prog || !prog.toolpath || prog.toolpath.length < 2) { dirty = true; return; }
    const p = prog.toolpath, r = prog.rapid || [];
    const feed = [], rapid = [];
    for (let i = 1; i < p.length; i++) {
      const seg = r[i] ? rapid : feed;
      seg.push(p[i - 1][0], p[i - 1][1], p[i - 1][2], p[i][0], p[i][1], p[i][2]);
    }
    if (feed.length) {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(feed, 3));
      const l = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0x39d0ff, depthTest: false, transparent: true, opacity: 0.9 }));
      l.renderOrder = 10;
      pathGroup.add(l);
    }
    if (rapid.length) {
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(rapid, 3));
      const l = new THREE.LineSegments(g, new THREE.LineDashedMaterial({ color: 0xff9f43, dashSize: 10, gapSize: 7, depthTest: false, transparent: true }));
      l.computeLineDistances();
      l.renderOrder = 10;
      pathGroup.add(l);
    }
    dirty = true;
  }

  return { setMachine, setPoints, setProgram, clearTrail, setTrailRecording, resetCamera };
}
