// tandem studio: the grid, drawn as SVG (crisp at any size), shared by the play page and
// the replays. Objects are lettered A, B, C, ... as the belief panel names them.
"use strict";

(function () {
  const NS = "http://www.w3.org/2000/svg";
  const CELL = 10;

  function el(name, attrs, parent) {
    const e = document.createElementNS(NS, name);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
    if (parent) parent.appendChild(e);
    return e;
  }

  function letter(i) {
    return String.fromCharCode(65 + i);
  }

  // The name of a belief entry: `o2` is object C, `none` no object.
  function intentionLabel(name) {
    const m = /^o(\d+)$/.exec(name);
    if (m) return "object " + letter(Number(m[1]));
    if (name === "none") return "no object (just moving)";
    return name;
  }

  function text(parent, x, y, s, cls) {
    const t = el("text", { x: x, y: y, "text-anchor": "middle", "dominant-baseline": "central", class: cls }, parent);
    t.textContent = s;
    return t;
  }

  // Draws `x` ({robot, human, objects}) on `layout` into `svg`; `belief` (optional) shades
  // each floor object by the robot's belief that it is the one wanted.
  function draw(svg, layout, x, belief) {
    while (svg.firstChild) svg.removeChild(svg.firstChild);
    const w = layout.width, h = layout.height;
    svg.setAttribute("viewBox", `-1 -1 ${w * CELL + 2} ${h * CELL + 2}`);
    svg.setAttribute("preserveAspectRatio", "xMidYMid meet");
    el("rect", { x: 0, y: 0, width: w * CELL, height: h * CELL, class: "floor" }, svg);
    for (let i = 0; i <= w; i++) el("line", { x1: i * CELL, y1: 0, x2: i * CELL, y2: h * CELL, class: "gridline" }, svg);
    for (let j = 0; j <= h; j++) el("line", { x1: 0, y1: j * CELL, x2: w * CELL, y2: j * CELL, class: "gridline" }, svg);
    for (const [cx, cy] of layout.walls) {
      el("rect", { x: cx * CELL, y: cy * CELL, width: CELL, height: CELL, class: "wall" }, svg);
    }
    const [bx, by] = layout.box;
    el("rect", { x: bx * CELL + 1, y: by * CELL + 1, width: CELL - 2, height: CELL - 2, rx: 1, class: "box" }, svg);
    const boxed = [...x.objects].filter((s) => s === "b").length;
    text(svg, bx * CELL + CELL / 2, by * CELL + CELL / 2 - 1.6, "box", "box-label");
    text(svg, bx * CELL + CELL / 2, by * CELL + CELL / 2 + 2, `${boxed}/${layout.objects.length}`, "box-count");
    const want = {};
    if (belief && belief.intentions) {
      for (const e of belief.intentions) want[e.name] = e.p;
    }
    layout.objects.forEach(([ox, oy], i) => {
      if (x.objects[i] !== "f") return;
      const g = el("g", { class: "object", "data-object": letter(i) }, svg);
      const p = want["o" + i];
      if (p !== undefined) {
        el("circle", { cx: ox * CELL + CELL / 2, cy: oy * CELL + CELL / 2, r: 4.6, class: "halo", "fill-opacity": (0.15 + 0.85 * p).toFixed(3) }, g);
      }
      el("rect", { x: ox * CELL + 2.6, y: oy * CELL + 2.6, width: CELL - 5.2, height: CELL - 5.2, rx: 0.8, class: "crate" }, g);
      text(g, ox * CELL + CELL / 2, oy * CELL + CELL / 2, letter(i), "crate-label");
    });
    const agent = (cell, cls, label, holding) => {
      const [ax, ay] = cell;
      const g = el("g", { class: cls }, svg);
      el("circle", { cx: ax * CELL + CELL / 2, cy: ay * CELL + CELL / 2, r: 3.8, class: "body" }, g);
      text(g, ax * CELL + CELL / 2, ay * CELL + CELL / 2, label, "agent-label");
      if (holding >= 0) {
        el("rect", { x: ax * CELL + CELL - 4.2, y: ay * CELL + 0.4, width: 3.8, height: 3.8, rx: 0.6, class: "carried" }, g);
        text(g, ax * CELL + CELL - 2.3, ay * CELL + 2.3, letter(holding), "carried-label");
      }
    };
    agent(x.robot, "robot", "R", [...x.objects].indexOf("r"));
    agent(x.human, "human", "you", [...x.objects].indexOf("h"));
  }

  // Bars of a belief: [{name, p}] into `div`, labelled by `label`.
  function bars(div, entries, label) {
    while (div.firstChild) div.removeChild(div.firstChild);
    for (const e of entries) {
      const row = document.createElement("div");
      row.className = "bar-row";
      row.dataset.name = e.name;
      const name = document.createElement("span");
      name.className = "bar-name";
      name.textContent = label(e.name);
      const track = document.createElement("span");
      track.className = "bar-track";
      const fill = document.createElement("span");
      fill.className = "bar-fill";
      fill.style.width = (100 * e.p).toFixed(1) + "%";
      track.appendChild(fill);
      const value = document.createElement("span");
      value.className = "bar-value";
      value.textContent = (100 * e.p).toFixed(0) + "%";
      row.append(name, track, value);
      div.appendChild(row);
    }
  }

  window.TandemGrid = { draw, bars, intentionLabel, letter };
})();
