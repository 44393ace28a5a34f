// stickleg view: draws one run from the JSON block above. No network, no
// libraries: two canvases, redrawn from the current time on every change.
"use strict";
(function () {
  const errors = [];
  window.addEventListener("error", (e) => {
    errors.push(String(e.message));
    document.documentElement.dataset.errors = String(errors.length);
  });

  const D = JSON.parse(document.getElementById("data").textContent);
  const G = D.geometry;
  const RED = "#d62728", BLUE = "#1f5fbf", GREY = "#888", INK = "#222";
  const DEG = Math.PI / 180;

  // ---- data ---------------------------------------------------------
  function decode(s) {
    const out = new Float64Array(s.d.length);
    let acc = 0;
    for (let i = 0; i < s.d.length; i++) {
      acc += s.d[i];
      out[i] = acc / s.scale;
    }
    return out;
  }
  const S = {};
  for (const k of Object.keys(D.series)) S[k] = decode(D.series[k]);
  const SPIKES = {};
  for (const k of Object.keys(D.spikes)) SPIKES[k] = decode(D.spikes[k]);
  const T0 = D.t0_ms, DT = D.step_ms, N = D.samples, T1 = T0 + (N - 1) * DT;

  // The value of a series at time t (linear between samples).
  function at(name, t) {
    const s = S[name];
    const x = Math.min(Math.max((t - T0) / DT, 0), N - 1);
    const i = Math.min(Math.floor(x), N - 2);
    const w = x - i;
    return s[i] + w * (s[i + 1] - s[i]);
  }
  function extent(names) {
    let lo = Infinity, hi = -Infinity;
    for (const n of names) {
      if (!S[n]) continue;
      for (const v of S[n]) { if (v < lo) lo = v; if (v > hi) hi = v; }
    }
    if (!(hi > lo)) { lo -= 1; hi += 1; }
    const pad = 0.05 * (hi - lo);
    return [lo - pad, hi + pad];
  }
  // First index with a[i] >= x in a sorted array.
  function lowerBound(a, x) {
    let lo = 0, hi = a.length;
    while (lo < hi) { const m = (lo + hi) >> 1; if (a[m] < x) lo = m + 1; else hi = m; }
    return lo;
  }
  function commandAt(t) {
    let c = null;
    for (const k of D.commands) if (k.t_ms <= t) c = k;
    return c;
  }

  // ---- canvases -----------------------------------------------------
  const W = 1160, LEG_H = 340;
  // A body's legs: every drawn column carries its leg (`front.alpha_deg`).
  const LEGS = D.legs || [];
  const BETA = LEGS.length ? LEGS[0] + ".beta_deg" : "beta_deg";
  const ROWS = LEGS.length ? bodyRows() : [
    { key: "overview", h: 34 },
    { key: "MN_pro", h: 16, label: "MN pro", color: RED },
    { key: "MN_ret", h: 16, label: "MN ret", color: BLUE },
    { key: "MN_lev", h: 16, label: "MN lev", color: BLUE },
    { key: "MN_dep", h: 16, label: "MN dep", color: RED },
    { key: "C12", h: 72, label: "C1, C2 [mV]", lines: [["C1.V", BLUE], ["C2.V", RED]] },
    { key: "C34", h: 72, label: "C3, C4 [mV]", lines: [["C3.V", BLUE], ["C4.V", RED]] },
    { key: "alpha", h: 84, label: "α [deg]", lines: [["alpha_deg", INK]],
      range: [G.alpha_protracted_deg - 8, G.alpha_retracted_deg + 8],
      marks: [G.alpha_protracted_deg, G.alpha_retracted_deg] },
    { key: "beta", h: 84, label: "β [deg]", lines: [["beta_deg", INK]],
      range: [G.beta_depressed_deg - 4, G.beta_levated_deg + 4],
      marks: [G.beta_depressed_deg, G.beta_trigger_deg, G.beta_levated_deg] },
  ];
  // A body: per leg, its four motoneurons' rasters and its α, shaded in
  // the leg's stance.
  function bodyRows() {
    const rows = [{ key: "overview", h: 34 }];
    for (const leg of LEGS) {
      for (const [m, color] of [["pro", RED], ["ret", BLUE], ["lev", BLUE], ["dep", RED]]) {
        rows.push({ key: `${leg}.MN_${m}`, h: 12, label: `${leg} ${m}`, color });
      }
      rows.push({ key: `${leg}.alpha`, h: 54, label: `${leg} α [deg]`, lines: [[`${leg}.alpha_deg`, INK]],
        range: [G.alpha_protracted_deg - 8, G.alpha_retracted_deg + 8], stance: `${leg}.beta_deg` });
    }
    return rows;
  }
  // The joints after the paper's two: a raster row per motoneuron after
  // the paper's four, and a row of the angle with its postures marked.
  const JOINTS = D.joints || [];
  const FIRST_MUSCLE_COLORS = [RED, BLUE];
  ROWS.splice(5, 0, ...JOINTS.flatMap((j) => j.muscles.map((m, i) => (
    { key: m.motoneuron, h: 16, label: m.motoneuron.replace("MN_", "MN "), color: FIRST_MUSCLE_COLORS[i] }))));
  for (const j of JOINTS) {
    const marks = j.postures.map((p) => p[1]);
    ROWS.push({ key: j.column, h: 84, label: j.column.replace("_deg", "") + " [deg]",
      lines: [[j.column, INK]], range: [Math.min(...marks) - 8, Math.max(...marks) + 8], marks });
  }
  for (let i = ROWS.length - 1; i >= 0; i--) {
    const r = ROWS[i];
    if (r.lines && !r.lines.some(([n]) => S[n])) ROWS.splice(i, 1);
  }
  const GAP = 6, AXIS_H = 26, LEFT = 92, RIGHT = 14;
  const TR_H = ROWS.reduce((h, r) => h + r.h + GAP, 0) + AXIS_H;
  for (const r of ROWS) if (r.lines && !r.range) r.range = extent(r.lines.map(([n]) => n));

  function setup(canvas, w, h) {
    const dpr = window.devicePixelRatio || 1;
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
    canvas.style.width = w + "px";
    canvas.style.height = h + "px";
    const ctx = canvas.getContext("2d");
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    return ctx;
  }
  const legCanvas = document.getElementById("leg");
  const trCanvas = document.getElementById("traces");
  const legCtx = setup(legCanvas, W, LEG_H);
  const trCtx = setup(trCanvas, W, TR_H);

  // ---- state and controls -------------------------------------------
  const state = { t: T0, playing: false, speed: 1, span: 2000, last: 0 };
  const playButton = document.getElementById("play");
  const speedSelect = document.getElementById("speed");
  const spanSelect = document.getElementById("span");
  const scrub = document.getElementById("scrub");
  const clock = document.getElementById("clock");
  document.getElementById("step").textContent = String(DT);
  document.getElementById("sha").textContent = D.trace_sha256 || "(not recorded)";
  scrub.min = String(T0);
  scrub.max = String(T1);
  scrub.step = String(DT / 2);

  function clamp(t) { return Math.min(Math.max(t, T0), T1); }
  function seek(t) { state.t = clamp(t); draw(); }
  function writeHash() {
    history.replaceState(null, "", "#t=" + state.t.toFixed(1));
  }
  function hashTime() {
    const m = /(?:^#|&)t=(-?[0-9]+(?:\.[0-9]*)?)/.exec(location.hash);
    return m ? Number(m[1]) : null;
  }
  function setPlaying(on) {
    if (on && state.t >= T1) state.t = T0; // play at the end starts over
    state.playing = on;
    playButton.textContent = state.playing ? "pause" : "play";
    if (state.playing) {
      state.last = performance.now();
      requestAnimationFrame(frame);
    } else {
      writeHash();
    }
  }
  function frame(now) {
    if (!state.playing) return;
    // A frame's timestamp is when the frame began, which can precede the
    // moment play was pressed: never step the clock backwards.
    state.t = clamp(state.t + Math.max(0, now - state.last) * state.speed);
    state.last = Math.max(now, state.last);
    draw();
    if (state.t >= T1) setPlaying(false);
    else requestAnimationFrame(frame);
  }
  playButton.addEventListener("click", () => setPlaying(!state.playing));
  // Space is the document's key (below); a focused button would otherwise
  // also take it as a click when the key comes up, and toggle twice.
  playButton.addEventListener("keyup", (e) => { if (e.key === " ") e.preventDefault(); });
  speedSelect.addEventListener("change", () => { state.speed = Number(speedSelect.value); });
  spanSelect.addEventListener("change", () => { state.span = Number(spanSelect.value); draw(); });
  scrub.addEventListener("input", () => { seek(Number(scrub.value)); });
  scrub.addEventListener("change", writeHash);
  window.addEventListener("hashchange", () => {
    const t = hashTime();
    if (t !== null && Math.abs(t - state.t) > 1e-6) seek(t);
  });
  document.addEventListener("keydown", (e) => {
    if (e.target === speedSelect || e.target === spanSelect) return;
    const big = e.shiftKey ? 100 : 10;
    const keys = {
      " ": () => setPlaying(!state.playing),
      ArrowLeft: () => seek(state.t - big),
      ArrowRight: () => seek(state.t + big),
      Home: () => seek(T0),
      End: () => seek(T1),
    };
    const act = keys[e.key];
    if (!act) return;
    e.preventDefault();
    act();
    if (!state.playing) writeHash();
  });
  trCanvas.addEventListener("click", (e) => {
    const rect = trCanvas.getBoundingClientRect();
    const x = e.clientX - rect.left, y = e.clientY - rect.top;
    if (x < LEFT || x > W - RIGHT) return;
    const [a, b] = y < ROWS[0].h ? [T0, T1] : windowOf(state.t);
    seek(a + ((x - LEFT) / (W - LEFT - RIGHT)) * (b - a));
    writeHash();
  });

  // ---- the leg --------------------------------------------------------
  // Muscle shading: k on a log scale from 10 to 2000 mN/mm² (the paper's
  // stationary moduli lie between 16 and 1868).
  function strength(k) {
    return Math.min(Math.max(Math.log(k / 10) / Math.log(200), 0), 1);
  }
  function muscle(ctx, from, to, color, k) {
    const s = strength(k);
    ctx.save();
    ctx.strokeStyle = color;
    ctx.globalAlpha = 0.25 + 0.75 * s;
    ctx.lineWidth = 3 + 11 * s;
    ctx.lineCap = "round";
    line(ctx, from, to);
    ctx.restore();
  }
  function line(ctx, a, b) {
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
  }
  function text(ctx, s, x, y, color, align) {
    ctx.fillStyle = color || INK;
    ctx.textAlign = align || "left";
    ctx.fillText(s, x, y);
  }
  function dashedRay(ctx, o, angle, len, color) {
    ctx.save();
    ctx.setLineDash([4, 4]);
    ctx.strokeStyle = color;
    ctx.lineWidth = 1;
    line(ctx, o, [o[0] + len * Math.cos(angle), o[1] + len * Math.sin(angle)]);
    ctx.restore();
  }
  function rod(ctx, a, b, width) {
    ctx.save();
    ctx.lineCap = "round";
    ctx.strokeStyle = INK; ctx.lineWidth = width + 3; line(ctx, a, b);
    ctx.strokeStyle = "#f4f1e8"; ctx.lineWidth = width; line(ctx, a, b);
    ctx.restore();
  }
  // A leg seen from above, from its joint J along the unit vector u: the
  // femur as a rod, the tibia, and the foot, filled in stance. `lengths`:
  // femur and tibia [px]; `sizes`: the rod's width and the foot's radius.
  function limb(ctx, J, u, lengths, sizes, onGround) {
    const [femur, tibia] = lengths, [width, radius] = sizes;
    const knee = [J[0] + femur * u[0], J[1] + femur * u[1]];
    rod(ctx, J, knee, width);
    const foot = [knee[0] + tibia * u[0], knee[1] + tibia * u[1]];
    ctx.strokeStyle = GREY; ctx.lineWidth = 3; line(ctx, knee, foot);
    ctx.beginPath(); ctx.arc(foot[0], foot[1], radius, 0, 2 * Math.PI);
    ctx.fillStyle = onGround ? INK : "#fff"; ctx.fill();
    ctx.strokeStyle = INK; ctx.lineWidth = 2; ctx.stroke();
  }
  function moduli(t) {
    return { pro: at("k_pro", t), ret: at("k_ret", t), lev: at("k_lev", t), dep: at("k_dep", t) };
  }
  // The femur–tibia joint, when the run has one: the first joint after
  // the paper's two, its angle the inner angle at the knee (180° is a
  // stretched leg). Without one the tibia is drawn at 85°.
  const FTI = JOINTS[0];
  function kneeAngle(t) { return FTI ? at(FTI.column, t) : 85; }

  // Top view (thorax–coxa joint, Fig. 4D geometry): anterior is up, the
  // leg points right; α is measured from the anterior body axis. Both
  // muscles insert on the femur at d from the joint; their origins lie on
  // the body axis at r in front of and behind the joint.
  function topView(ctx, t, k, onGround) {
    const alpha = at("alpha_deg", t);
    const J = [150, 196], mm = 24, femur = 125, tibia = 65;
    ctx.fillStyle = "#ece8dc";
    ctx.fillRect(40, 30, J[0] - 40, 290);
    ctx.strokeStyle = INK; ctx.lineWidth = 2;
    line(ctx, [J[0], 30], [J[0], 320]);
    text(ctx, "anterior ↑", 48, 48, GREY);
    text(ctx, "thorax", 48, 312, GREY);
    const dir = (a) => [Math.sin(a * DEG), -Math.cos(a * DEG)];
    // The range of α: the two extremes as rays, an arc between them with
    // the ends labelled, near the joint where nothing else is drawn.
    const angle = (a) => Math.atan2(dir(a)[1], dir(a)[0]);
    const [lo, hi] = [G.alpha_protracted_deg, G.alpha_retracted_deg];
    for (const a of [lo, hi]) dashedRay(ctx, J, angle(a), femur + tibia + 10, "#bbb");
    ctx.save();
    ctx.strokeStyle = "#bbb"; ctx.setLineDash([2, 3]);
    ctx.beginPath(); ctx.arc(J[0], J[1], 78, angle(lo), angle(hi)); ctx.stroke();
    ctx.restore();
    // Each label on the side of its ray away from the range, so the femur
    // at an extreme does not cover it.
    for (const [a, dx, dy] of [[lo, -34, 0], [hi, 4, 14]]) {
      text(ctx, a + "°", J[0] + 84 * dir(a)[0] + dx, J[1] + 84 * dir(a)[1] + dy, GREY);
    }
    const u = dir(alpha);
    const P0 = [J[0], J[1] - G.pr_r_mm * mm], R0 = [J[0], J[1] + G.pr_r_mm * mm];
    const A = [J[0] + G.pr_d_mm * mm * u[0], J[1] + G.pr_d_mm * mm * u[1]];
    muscle(ctx, P0, A, RED, k.pro);
    muscle(ctx, R0, A, BLUE, k.ret);
    limb(ctx, J, u, [femur, tibia], [9, 7], onGround);
    ctx.beginPath(); ctx.arc(J[0], J[1], 5, 0, 2 * Math.PI); ctx.fillStyle = INK; ctx.fill();
    ctx.font = "13px 'DejaVu Sans', sans-serif";
    text(ctx, "top view: protraction ↔ retraction", 40, 18, INK);
    text(ctx, "α = " + alpha.toFixed(1) + "°", 400, 60, INK);
    text(ctx, "protractor k = " + k.pro.toFixed(0) + " mN/mm²", 400, 84, RED);
    text(ctx, "retractor k = " + k.ret.toFixed(0) + " mN/mm²", 400, 104, BLUE);
    text(ctx, onGround ? "foot on the ground (stance)" : "foot in the air (swing)", 400, 300, onGround ? INK : GREY);
  }

  // Side view (coxa–trochanter joint, Fig. 4C): β is the femur's elevation
  // from the stretched joint; the levator runs above the joint, the
  // depressor below. The ground is where the foot is at the trigger angle.
  function sideView(ctx, t, k, onGround) {
    const beta = at("beta_deg", t);
    const ox = 600, B = [ox + 130, 120], coxa = 70, femur = 170, tibia = 150, mm = 9;
    const cx = -40 * DEG;
    const polar = (o, a, len) => [o[0] + len * Math.cos(a), o[1] - len * Math.sin(a)];
    const body = polar(B, cx + Math.PI, coxa);
    const knee0 = kneeAngle(t);
    // The ground stays where the foot is at the trigger angle with the
    // knee at its mean posture (85° for the paper's leg).
    const kneeRest = FTI ? (FTI.postures[0][1] + FTI.postures[1][1]) / 2 : 85;
    const footAt = (b) => polar(polar(B, cx + b * DEG, femur), cx + b * DEG - (180 - kneeRest) * DEG, tibia);
    const groundY = footAt(G.beta_trigger_deg)[1];
    ctx.fillStyle = "#ece8dc";
    ctx.fillRect(ox + 10, 30, body[0] - ox - 10, 200);
    ctx.fillStyle = onGround ? "#8a7a5a" : "#cfc6b0";
    ctx.fillRect(ox + 10, groundY, 540, 4);
    text(ctx, "ground", ox + 500, groundY + 18, GREY);
    for (const b of [G.beta_depressed_deg, G.beta_trigger_deg, G.beta_levated_deg]) {
      dashedRay(ctx, B, cx + b * DEG, femur + 30, b === G.beta_trigger_deg ? "#c9a227" : "#bbb");
    }
    const fa = cx + beta * DEG;
    const knee = polar(B, fa, femur);
    const ta = fa - (180 - knee0) * DEG;
    let foot = polar(knee, ta, tibia);
    if (foot[1] > groundY) {
      const w = (groundY - knee[1]) / (foot[1] - knee[1]);
      foot = [knee[0] + w * (foot[0] - knee[0]), groundY];
    }
    const r = G.ld_r_mm * mm, up = (a) => [-Math.sin(a), -Math.cos(a)];
    const off = (p, a, s) => [p[0] + s * r * up(a)[0], p[1] + s * r * up(a)[1]];
    const onCoxa = polar(B, cx + Math.PI, 45), onFemur = polar(B, fa, 45);
    muscle(ctx, off(onCoxa, cx, 1), off(onFemur, fa, 1), BLUE, k.lev);
    muscle(ctx, off(onCoxa, cx, -1), off(onFemur, fa, -1), RED, k.dep);
    rod(ctx, body, B, 8);
    rod(ctx, B, knee, 9);
    if (FTI) {
      // Flexor on the knee's inner side, extensor on its outer, each from
      // the femur's middle to the tibia just past the knee.
      const [flexor, extensor] = FTI.muscles;
      const mid = polar(B, fa, femur * 0.45), onTibia = polar(knee, ta, 22);
      const side = (p, a, s) => [p[0] + s * 7 * Math.sin(a), p[1] + s * 7 * Math.cos(a)];
      muscle(ctx, side(mid, fa, 1), side(onTibia, ta, -1), RED, at(flexor.k, t));
      muscle(ctx, side(mid, fa, -1), side(knee, fa, -1), BLUE, at(extensor.k, t));
      rod(ctx, knee, foot, 5);
      ctx.beginPath(); ctx.arc(knee[0], knee[1], 4, 0, 2 * Math.PI); ctx.fillStyle = INK; ctx.fill();
      text(ctx, FTI.column.replace("_deg", "") + " = " + knee0.toFixed(1) + "° (" + FTI.name + ")", ox + 360, 152, INK);
      text(ctx, flexor.name + " k = " + at(flexor.k, t).toFixed(0) + " mN/mm²", ox + 360, 176, RED);
      text(ctx, extensor.name + " k = " + at(extensor.k, t).toFixed(0) + " mN/mm²", ox + 360, 196, BLUE);
    } else {
      ctx.strokeStyle = GREY; ctx.lineWidth = 3; line(ctx, knee, foot);
    }
    ctx.beginPath(); ctx.arc(B[0], B[1], 5, 0, 2 * Math.PI); ctx.fillStyle = INK; ctx.fill();
    ctx.beginPath(); ctx.arc(foot[0], foot[1], 6, 0, 2 * Math.PI);
    ctx.fillStyle = onGround ? INK : "#fff"; ctx.fill();
    ctx.strokeStyle = INK; ctx.lineWidth = 2; ctx.stroke();
    text(ctx, "side view: levation ↔ depression", ox + 10, 18, INK);
    text(ctx, "β = " + beta.toFixed(1) + "°", ox + 360, 60, INK);
    text(ctx, "levator k = " + k.lev.toFixed(0) + " mN/mm²", ox + 360, 84, BLUE);
    text(ctx, "depressor k = " + k.dep.toFixed(0) + " mN/mm²", ox + 360, 104, RED);
    text(ctx, "ground contact below β = " + G.beta_trigger_deg + "°", ox + 360, 128, "#9a7a10");
  }

  // A body from above: anterior up, the legs' thorax–coxa joints along the
  // body axis (the first leg at the front), each leg pointing right at its
  // α from the anterior axis, its foot filled in stance.
  function drawBody(ctx, t) {
    const X = 300, top = 50, span = LEG_H - 110, femur = 72, tibia = 36;
    ctx.fillStyle = "#ece8dc";
    ctx.fillRect(X - 40, 30, 40, LEG_H - 50);
    ctx.strokeStyle = INK; ctx.lineWidth = 2;
    line(ctx, [X, 30], [X, LEG_H - 20]);
    text(ctx, "top view of the body: anterior ↑", 40, 18, INK);
    const dir = (a) => [Math.sin(a * DEG), -Math.cos(a * DEG)];
    LEGS.forEach((leg, i) => {
      const J = [X, top + (LEGS.length > 1 ? (i * span) / (LEGS.length - 1) : span / 2)];
      const alpha = at(`${leg}.alpha_deg`, t);
      const onGround = at(`${leg}.beta_deg`, t) < G.beta_trigger_deg;
      for (const a of [G.alpha_protracted_deg, G.alpha_retracted_deg]) {
        dashedRay(ctx, J, Math.atan2(dir(a)[1], dir(a)[0]), femur + tibia + 8, "#bbb");
      }
      const u = dir(alpha);
      limb(ctx, J, u, [femur, tibia], [7, 6], onGround);
      text(ctx, leg, X - 48, J[1] + 4, INK, "right");
      text(ctx, `${leg}: α = ${alpha.toFixed(1)}°, ${onGround ? "stance" : "swing"}`,
        640, J[1] + 4, onGround ? INK : GREY);
    });
  }

  function drawLeg(t) {
    const ctx = legCtx;
    ctx.clearRect(0, 0, W, LEG_H);
    ctx.font = "13px 'DejaVu Sans', sans-serif";
    ctx.textBaseline = "alphabetic";
    if (LEGS.length) { drawBody(ctx, t); return; }
    const k = moduli(t);
    const onGround = at("beta_deg", t) < G.beta_trigger_deg;
    topView(ctx, t, k, onGround);
    sideView(ctx, t, k, onGround);
    ctx.strokeStyle = "#ddd"; ctx.lineWidth = 1;
    line(ctx, [590, 10], [590, LEG_H - 10]);
  }

  // ---- the traces -----------------------------------------------------
  function windowOf(t) {
    if (!(state.span > 0) || state.span >= T1 - T0) return [T0, T1];
    let a = T0 + Math.floor((t - T0) / state.span) * state.span;
    // At the very end, stay on the last page rather than open an empty one.
    if (a + 1e-9 >= T1 && a > T0) a -= state.span;
    return [a, a + state.span];
  }
  // A series from a to b as one min/max pair per pixel column.
  function plotSeries(ctx, name, a, b, y0, h, range, color) {
    const s = S[name];
    if (!s) return;
    const x0 = LEFT, w = W - LEFT - RIGHT;
    const yOf = (v) => y0 + h - ((v - range[0]) / (range[1] - range[0])) * h;
    const i0 = Math.max(0, Math.floor((a - T0) / DT)), i1 = Math.min(N - 1, Math.ceil((b - T0) / DT));
    ctx.save();
    ctx.beginPath(); ctx.rect(x0, y0 - 1, w, h + 2); ctx.clip();
    ctx.strokeStyle = color; ctx.lineWidth = 1.3;
    ctx.beginPath();
    let col = -1, lo = 0, hi = 0, first = true;
    const flush = () => {
      const x = x0 + col + 0.5;
      if (first) { ctx.moveTo(x, yOf(lo)); first = false; } else ctx.lineTo(x, yOf(lo));
      ctx.lineTo(x, yOf(hi));
    };
    for (let i = i0; i <= i1; i++) {
      const c = Math.floor(((T0 + i * DT - a) / (b - a)) * w);
      const v = s[i];
      if (c !== col) { if (col >= 0 || i > i0) flush(); col = c; lo = hi = v; }
      else { if (v < lo) lo = v; if (v > hi) hi = v; }
    }
    flush();
    ctx.stroke();
    ctx.restore();
  }
  function drawRow(ctx, r, y, a, b) {
    const xOf = (t) => LEFT + ((t - a) / (b - a)) * (W - LEFT - RIGHT);
    ctx.fillStyle = "#fafafa";
    ctx.fillRect(LEFT, y, W - LEFT - RIGHT, r.h);
    if (r.key === "beta" || r.key === "overview" || r.stance) {
      shadeStance(ctx, y, r.h, a, b, xOf, r.stance || BETA);
    }
    if (r.marks) {
      ctx.strokeStyle = "#ccc"; ctx.lineWidth = 1;
      for (const m of r.marks) {
        const yy = y + r.h - ((m - r.range[0]) / (r.range[1] - r.range[0])) * r.h;
        line(ctx, [LEFT, yy], [W - RIGHT, yy]);
        text(ctx, String(m), LEFT - 6, yy + 4, GREY, "right");
      }
    }
    if (r.lines) for (const [n, c] of r.lines) plotSeries(ctx, n, a, b, y, r.h, r.range, c);
    if (SPIKES[r.key]) {
      const s = SPIKES[r.key];
      ctx.strokeStyle = r.color; ctx.lineWidth = 1;
      ctx.beginPath();
      for (let i = lowerBound(s, a); i < s.length && s[i] <= b; i++) {
        const x = Math.round(xOf(s[i])) + 0.5;
        ctx.moveTo(x, y + 2); ctx.lineTo(x, y + r.h - 2);
      }
      ctx.stroke();
    }
    if (r.key === "overview") {
      plotSeries(ctx, BETA, a, b, y, r.h,
        [G.beta_depressed_deg - 4, G.beta_levated_deg + 4], "#777");
    }
    text(ctx, r.key === "overview" ? "whole run" : r.label, LEFT - 8,
      y + r.h / 2 + 4, r.color || INK, "right");
  }
  function shadeStance(ctx, y, h, a, b, xOf, beta) {
    const s = S[beta];
    ctx.fillStyle = "rgba(138, 122, 90, 0.16)";
    let start = null;
    const i0 = Math.max(0, Math.floor((a - T0) / DT)), i1 = Math.min(N - 1, Math.ceil((b - T0) / DT));
    for (let i = i0; i <= i1 + 1; i++) {
      const down = i <= i1 && s[i] < G.beta_trigger_deg;
      if (down && start === null) start = i;
      if (!down && start !== null) {
        const xa = xOf(T0 + start * DT), xb = xOf(T0 + (i - 1) * DT);
        ctx.fillRect(xa, y, Math.max(xb - xa, 1), h);
        start = null;
      }
    }
  }
  function timeAxis(ctx, y, a, b) {
    const xOf = (t) => LEFT + ((t - a) / (b - a)) * (W - LEFT - RIGHT);
    const span = b - a;
    const step = [10, 20, 50, 100, 200, 500, 1000, 2000, 5000].find((s) => span / s <= 12) || 10000;
    ctx.strokeStyle = GREY; ctx.lineWidth = 1;
    line(ctx, [LEFT, y], [W - RIGHT, y]);
    for (let t = Math.ceil(a / step) * step; t <= b + 1e-9; t += step) {
      const x = xOf(t);
      line(ctx, [x, y], [x, y + 4]);
      text(ctx, String(t), x, y + 16, GREY, "center");
    }
    text(ctx, "t [ms]", LEFT - 24, y + 16, GREY, "right");
  }
  function drawTraces(t) {
    const ctx = trCtx;
    ctx.clearRect(0, 0, W, TR_H);
    ctx.font = "12px 'DejaVu Sans', sans-serif";
    const [a, b] = windowOf(t);
    const xOf = (u, lo, hi) => LEFT + ((u - lo) / (hi - lo)) * (W - LEFT - RIGHT);
    let y = 0;
    const top = ROWS[0].h + GAP;
    for (const r of ROWS) {
      if (r.key === "overview") drawRow(ctx, r, y, T0, T1);
      else drawRow(ctx, r, y, a, b);
      y += r.h + GAP;
    }
    timeAxis(ctx, y, a, b);
    // The shown window on the overview, the commands, the cursor.
    ctx.strokeStyle = INK; ctx.lineWidth = 1;
    ctx.strokeRect(xOf(a, T0, T1), 0.5, Math.max(xOf(b, T0, T1) - xOf(a, T0, T1), 2), ROWS[0].h - 1);
    for (const c of D.commands) {
      if (c.t_ms <= T0) continue;
      ctx.save();
      ctx.strokeStyle = "#2a9d4b"; ctx.setLineDash([5, 3]); ctx.lineWidth = 1.5;
      const xo = xOf(c.t_ms, T0, T1);
      line(ctx, [xo, 0], [xo, ROWS[0].h]);
      if (c.t_ms >= a && c.t_ms <= b) {
        const x = xOf(c.t_ms, a, b);
        line(ctx, [x, top], [x, y]);
        text(ctx, "→ " + c.direction, x + 4, top + 10, "#2a9d4b");
      }
      ctx.restore();
    }
    ctx.strokeStyle = "#000"; ctx.lineWidth = 1.5;
    const xc = xOf(t, a, b);
    line(ctx, [xc, top], [xc, y]);
    const xo = xOf(t, T0, T1);
    line(ctx, [xo, 0], [xo, ROWS[0].h]);
  }

  function draw() {
    const t = state.t;
    drawLeg(t);
    // What the side view drew at the knee [deg], for tests and readers.
    document.documentElement.dataset.knee = kneeAngle(t).toFixed(2);
    drawTraces(t);
    const c = commandAt(t);
    clock.textContent = "t = " + t.toFixed(1) + " ms" + (c ? " · " + c.direction : "");
    scrub.value = String(t);
  }

  const start = hashTime();
  state.t = clamp(start === null ? T0 : start);
  const speed = /(?:^#|&)speed=([0-9.]+)/.exec(location.hash);
  if (speed && [...speedSelect.options].some((o) => o.value === speed[1])) {
    speedSelect.value = speed[1];
    state.speed = Number(speed[1]);
  }
  draw();
  if (/(?:^#|&)play(?:&|$)/.test(location.hash)) setPlaying(true);
  const rect = legCanvas.getBoundingClientRect();
  const root = document.documentElement;
  root.dataset.legRect = [rect.left + scrollX, rect.top + scrollY, rect.width, rect.height]
    .map((v) => Math.round(v)).join(",");
  root.dataset.rows = ROWS.map((r) => r.key).join(",");
  root.dataset.view = "ready";
})();
