// tandem studio: the admin page and the replays. The token is sent as a bearer header,
// never in an address, and kept for this browser tab only (sessionStorage).
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const page = document.body.dataset.page;
  let token = sessionStorage.getItem("tandem-admin-token") || "";

  async function call(path) {
    const r = await fetch(path, { headers: { Authorization: "Bearer " + token } });
    return r;
  }

  function cell(row, text) {
    const td = document.createElement("td");
    td.textContent = text;
    row.appendChild(td);
    return td;
  }

  async function loadAdmin() {
    const r = await call("/admin/api/summary");
    if (r.status === 401) {
      $("login-error").textContent = "That is not the token.";
      $("admin").hidden = true;
      return;
    }
    const s = await r.json();
    $("login").hidden = true;
    $("admin").hidden = false;
    $("title").textContent = s.title + ": admin";
    const head = $("participants").tHead;
    head.replaceChildren();
    const hr = head.insertRow();
    for (const h of ["#", "participant", "episode", "done"].concat(s.conditions)) {
      const th = document.createElement("th");
      th.textContent = h;
      hr.appendChild(th);
    }
    const body = $("participants").tBodies[0];
    body.replaceChildren();
    for (const p of s.participants) {
      const row = body.insertRow();
      cell(row, p.number);
      cell(row, p.participant);
      cell(row, `${Math.min(p.episode + 1, p.episodes)} of ${p.episodes}`);
      cell(row, p.finished ? "yes" : "no");
      for (const c of s.conditions) cell(row, `${p.progress[c]} / ${s.episodes_per_condition}`);
    }
    const eps = $("episodes").tBodies[0];
    eps.replaceChildren();
    for (const e of s.episodes) {
      const row = eps.insertRow();
      cell(row, e.participant);
      cell(row, e.episode + 1);
      cell(row, e.condition);
      cell(row, e.robot);
      cell(row, e.steps);
      cell(row, e.total_return === null ? "" : e.total_return.toFixed(1));
      cell(row, e.finished ? (e.completed ? "complete" : "cut off") : "playing");
      const replayCell = cell(row, "");
      if (e.steps > 0) {
        const a = document.createElement("a");
        a.href = "/replay/" + e.key;
        a.textContent = "replay";
        replayCell.appendChild(a);
      }
    }
    $("files-block").hidden = s.replays.length === 0;
    const files = $("files");
    files.replaceChildren();
    for (const k of s.replays) {
      const li = document.createElement("li");
      const a = document.createElement("a");
      a.href = "/replay/" + k;
      a.textContent = k;
      li.appendChild(a);
      files.appendChild(li);
    }
    const l = s.step_latency;
    $("latency").textContent = l.p50_ms === null ? "no step yet" :
      `${l.steps} steps; server-side step latency p50 ${l.p50_ms.toFixed(2)} ms, p99 ${l.p99_ms.toFixed(2)} ms`;
  }

  async function download() {
    const r = await call("/admin/export");
    if (r.status !== 200) return;
    const blob = await r.blob();
    const a = document.createElement("a");
    a.href = URL.createObjectURL(blob);
    a.download = "study.jsonl";
    document.body.appendChild(a);
    a.click();
    a.remove();
  }

  async function loadReplay() {
    const key = decodeURIComponent(window.location.pathname.split("/").pop());
    const r = await call("/admin/api/replay/" + encodeURIComponent(key));
    if (r.status === 401) {
      $("login").hidden = false;
      $("login-error").textContent = token ? "That is not the token." : "";
      return;
    }
    if (r.status !== 200) {
      $("title").textContent = "No such episode";
      return;
    }
    const data = await r.json();
    $("login").hidden = true;
    $("replay").hidden = false;
    $("title").textContent = data.title;
    $("note").textContent = data.note || "";
    let i = 0;
    let timer = null;
    const n = data.steps.length;
    const show = () => {
      window.TandemGrid.draw($("grid"), data.layout, data.frames[i], null);
      $("position").textContent = `step ${i} of ${n}`;
      if (i < n) {
        const s = data.steps[i];
        $("moves").textContent = `next: you ${s.human}, the robot ${s.robot}`;
        $("happened").textContent = s.events.length ? "then: " + s.events.join(", ") : "";
      } else {
        $("moves").textContent = "the end";
        $("happened").textContent = "";
      }
    };
    const go = (j) => { i = Math.max(0, Math.min(n, j)); show(); };
    $("first").onclick = () => go(0);
    $("prev").onclick = () => go(i - 1);
    $("fwd").onclick = () => go(i + 1);
    $("last").onclick = () => go(n);
    $("play").onclick = () => {
      if (timer) { clearInterval(timer); timer = null; $("play").textContent = "play"; return; }
      $("play").textContent = "pause";
      timer = setInterval(() => { if (i >= n) { clearInterval(timer); timer = null; $("play").textContent = "play"; } else go(i + 1); }, 400);
    };
    document.addEventListener("keydown", (e) => {
      if (e.key === "ArrowRight") go(i + 1);
      if (e.key === "ArrowLeft") go(i - 1);
    });
    show();
  }

  const load = page === "admin" ? loadAdmin : loadReplay;
  $("login").addEventListener("submit", (e) => {
    e.preventDefault();
    token = $("token").value.trim();
    sessionStorage.setItem("tandem-admin-token", token);
    load();
  });
  if (page === "admin") {
    $("export").addEventListener("click", download);
    $("refresh").addEventListener("click", loadAdmin);
  }
  if (token) load();
  else $("login").hidden = false;
})();
