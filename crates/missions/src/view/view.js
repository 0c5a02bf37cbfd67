// mmocic view: draws the state the server gives (/state), live or at a replay time.
"use strict";
(function () {
  const NS = "http://www.w3.org/2000/svg";
  const svg = document.getElementById("map");
  const world = document.getElementById("world");
  const view = { scale: 3, cx: 0, cy: 0, fitted: false };
  const app = { mode: "live", start: 0, end: 0, time: 0, playing: true, speed: 1,
    state: null, selected: null, frames: 0 };
  window.mmocicView = app;

  function el(tag, attrs, parent) {
    const e = document.createElementNS(NS, tag);
    for (const k in attrs) e.setAttribute(k, attrs[k]);
    (parent || world).appendChild(e);
    return e;
  }
  // Screen coordinates of local (x, y): y up, as pMarineViewer.
  function sx(x) { return (x - view.cx) * view.scale + svg.clientWidth / 2; }
  function sy(y) { return -(y - view.cy) * view.scale + svg.clientHeight / 2; }

  function field(spec, key) {
    const i = spec.indexOf("}");
    const tail = key === "pts" ? spec : (i >= 0 ? spec.slice(i) : spec);
    for (const kv of tail.split(",")) {
      const j = kv.indexOf("=");
      if (j > 0 && kv.slice(0, j).trim().toLowerCase() === key) return kv.slice(j + 1).trim();
    }
    return null;
  }
  function pts(spec) {
    const m = /pts\s*=\s*\{([^}]*)\}/.exec(spec);
    if (!m) return [];
    return m[1].split(":").map(p => p.split(",").map(Number)).filter(p => p.length >= 2 && !isNaN(p[0]) && !isNaN(p[1]));
  }
  function color(c, dflt) { return c ? c.replace(/_/g, "") : dflt; }

  function fit(s) {
    let xs = [], ys = [];
    const add = (x, y) => { if (isFinite(x) && isFinite(y)) { xs.push(x); ys.push(y); } };
    if (s.region) pts(s.region).forEach(p => add(p[0], p[1]));
    for (const n in s.vehicles) add(s.vehicles[n].x, s.vehicles[n].y);
    for (const id in s.swimmers) add(s.swimmers[id].x, s.swimmers[id].y);
    if (!xs.length) return;
    const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
    view.cx = (x0 + x1) / 2; view.cy = (y0 + y1) / 2;
    view.scale = 0.85 * Math.min(svg.clientWidth / Math.max(x1 - x0, 10), svg.clientHeight / Math.max(y1 - y0, 10));
    view.fitted = true;
  }

  function poly(points, attrs, closed) {
    const d = points.map(p => sx(p[0]).toFixed(1) + "," + sy(p[1]).toFixed(1)).join(" ");
    return el(closed ? "polygon" : "polyline", Object.assign({ points: d }, attrs));
  }

  function drawObject(key, spec) {
    const kind = key.split("/")[0];
    const ec = color(field(spec, "edge_color"), "#ccc");
    const vc = color(field(spec, "vertex_color"), ec);
    const x = parseFloat(field(spec, "x")), y = parseFloat(field(spec, "y"));
    const label = field(spec, "label") || "";
    let g = el("g", { class: "view-" + kind.toLowerCase(), "data-label": label });
    if (kind === "POLYGON" || kind === "SEGLIST") {
      const p = pts(spec);
      g.appendChild(poly(p, { fill: kind === "POLYGON" ? color(field(spec, "fill_color"), "none") : "none",
        "fill-opacity": field(spec, "fill_transparency") || 0.1, stroke: ec, "stroke-width": 1 }, kind === "POLYGON"));
      for (const q of p) g.appendChild(el("circle", { cx: sx(q[0]), cy: sy(q[1]), r: 2, fill: vc }));
    } else if (kind === "POINT") {
      const r = parseFloat(field(spec, "vertex_size") || "4") / 2;
      g.appendChild(el("circle", { cx: sx(x), cy: sy(y), r: r, fill: color(field(spec, "vertex_color"), "#ff0") }));
    } else if (kind === "CIRCLE") {
      const rad = parseFloat(field(spec, "radius") || "1");
      g.appendChild(el("circle", { cx: sx(x), cy: sy(y), r: rad * view.scale, fill: color(field(spec, "fill_color"), "none"),
        "fill-opacity": field(spec, "fill_transparency") || 0.1, stroke: ec }));
    } else if (kind === "MARKER") {
      const w = parseFloat(field(spec, "width") || "3") * view.scale;
      const c = color(field(spec, "color") || field(spec, "primary_color"), "#f0f");
      const type = field(spec, "type") || "circle";
      if (type === "square" || type === "efield") {
        g.appendChild(el("rect", { x: sx(x) - w / 2, y: sy(y) - w / 2, width: w, height: w, fill: c }));
      } else if (type === "triangle" || type === "kelp") {
        g.appendChild(el("polygon", { points: `${sx(x)},${sy(y) - w / 2} ${sx(x) - w / 2},${sy(y) + w / 2} ${sx(x) + w / 2},${sy(y) + w / 2}`, fill: c }));
      } else if (type === "diamond" || type === "gateway") {
        g.appendChild(el("polygon", { points: `${sx(x)},${sy(y) - w / 2} ${sx(x) - w / 2},${sy(y)} ${sx(x)},${sy(y) + w / 2} ${sx(x) + w / 2},${sy(y)}`, fill: c }));
      } else {
        g.appendChild(el("circle", { cx: sx(x), cy: sy(y), r: w / 2, fill: c }));
      }
    }
    if (label && kind !== "POLYGON" && kind !== "SEGLIST" && isFinite(x)) {
      const t = el("text", { x: sx(x) + 4, y: sy(y) - 4, class: "label" }, g);
      t.textContent = label;
    }
  }

  function draw(s) {
    app.state = s;
    while (world.firstChild) world.removeChild(world.firstChild);
    if (!view.fitted) fit(s);
    if (s.region) {
      el("g", { id: "opregion" }).appendChild(poly(pts(s.region), { fill: "#888", "fill-opacity": 0.12, stroke: "#bbb", "stroke-width": 1.5 }, true));
    }
    for (const k in s.objects) drawObject(k, s.objects[k]);
    let found = 0, total = 0;
    for (const id in s.swimmers) {
      const w = s.swimmers[id];
      total++; if (w.found) found++;
      if (!isFinite(w.x)) continue;
      el("circle", { class: "swimmer", "data-id": id, "data-state": w.found ? "found" : "unfound",
        "data-finder": w.finder, cx: sx(w.x), cy: sy(w.y), r: 4, stroke: "#000" });
    }
    document.getElementById("swimcount").textContent = total ? `swimmers ${found}/${total} found` : "";
    for (const name in s.vehicles) {
      const v = s.vehicles[name];
      if (v.trail.length > 1) poly(v.trail, { class: "trail", fill: "none", stroke: color(v.color, "#ff0"), "stroke-opacity": 0.5, "stroke-width": 1 });
      const g = el("g", { class: "vehicle", "data-vname": name, "data-x": v.x, "data-y": v.y, "data-heading": v.heading,
        transform: `translate(${sx(v.x).toFixed(1)},${sy(v.y).toFixed(1)})`, style: "cursor:pointer" });
      const L = Math.max(8, 3 * view.scale);
      el("polygon", { points: `0,${-L} ${L * 0.35},${L * 0.5} ${-L * 0.35},${L * 0.5}`, fill: color(v.color, "yellow"),
        stroke: name === app.selected ? "#fff" : "#000", transform: `rotate(${v.heading})` }, g);
      const t = el("text", { x: L * 0.6, y: -L * 0.6 }, g);
      t.textContent = name;
      g.addEventListener("click", ev => { ev.stopPropagation(); app.selected = name; showPanel(); draw(app.state); });
    }
    // Time since start (pMarineViewer's), not epoch seconds.
    document.getElementById("clock").textContent = "t = " + (s.time - (s.start || 0)).toFixed(2) + " s";
    document.getElementById("warp").textContent = app.mode === "live" ? "warp " + s.warp : "";
    if (app.mode === "replay") document.getElementById("slider").value = s.time;
    showPanel();
    app.frames++;
  }

  function showPanel() {
    const p = document.getElementById("panel");
    const v = app.state && app.selected && app.state.vehicles[app.selected];
    p.textContent = v ? `${app.selected}\nx=${v.x} y=${v.y}\nheading=${v.heading} speed=${v.speed}\nhelm: ${v.mode}\nt=${(v.t - (app.state.start || 0)).toFixed(2)} s\n\n${v.report.split(",").join("\n")}` : "click a vehicle";
  }

  async function fetchState(t) {
    const url = app.mode === "replay" ? "/state?t=" + t : "/state";
    const r = await fetch(url, { cache: "no-store" });
    return r.json();
  }

  app.seek = async function (t) {
    app.time = Math.max(app.start, Math.min(app.end, t));
    draw(await fetchState(app.time));
    return app.time;
  };

  async function tick() {
    try {
      if (app.mode === "live") {
        draw(await fetchState());
      } else if (app.playing) {
        const t = app.time + 0.2 * app.speed;
        if (t >= app.end) { app.playing = false; document.getElementById("play").textContent = "play"; }
        await app.seek(t);
      }
    } catch (e) { document.getElementById("mode").textContent = "error: " + e; }
    setTimeout(tick, 200);
  }

  // Zoom (wheel) and pan (drag).
  svg.addEventListener("wheel", ev => { ev.preventDefault(); view.scale *= ev.deltaY < 0 ? 1.15 : 1 / 1.15; if (app.state) draw(app.state); });
  let drag = null;
  svg.addEventListener("mousedown", ev => { drag = { x: ev.clientX, y: ev.clientY, cx: view.cx, cy: view.cy }; });
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", ev => {
    if (!drag) return;
    view.cx = drag.cx - (ev.clientX - drag.x) / view.scale;
    view.cy = drag.cy + (ev.clientY - drag.y) / view.scale;
    if (app.state) draw(app.state);
  });
  document.getElementById("fit").onclick = () => { view.fitted = false; if (app.state) draw(app.state); };
  document.getElementById("play").onclick = () => {
    app.playing = !app.playing;
    if (app.playing && app.time >= app.end) app.time = app.start;
    document.getElementById("play").textContent = app.playing ? "pause" : "play";
  };
  document.getElementById("speed").onchange = e => { app.speed = parseFloat(e.target.value); };
  document.getElementById("slider").oninput = e => { app.playing = false; document.getElementById("play").textContent = "play"; app.seek(parseFloat(e.target.value)); };

  fetch("/info").then(r => r.json()).then(info => {
    app.mode = info.mode;
    document.getElementById("mode").textContent = info.mode;
    const slider = document.getElementById("slider");
    if (info.mode === "replay") {
      app.start = info.start; app.end = info.end; app.time = info.start;
      slider.min = info.start; slider.max = info.end;
    } else {
      slider.style.display = "none";
      document.getElementById("play").style.display = "none";
      document.getElementById("speed").parentNode.style.display = "none";
    }
    app.ready = true;
    tick();
  });
})();
