// tandem studio: the participant's page. One step is in flight at a time; a key pressed
// meanwhile is kept and sent next. A step that fails on the network is sent again with the
// same `t` (the server answers a retry with the stored result and never steps twice).
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const G = window.TandemGrid;
  const KEYS = {
    ArrowUp: "north", ArrowDown: "south", ArrowRight: "east", ArrowLeft: "west",
    w: "north", s: "south", d: "east", a: "west", W: "north", S: "south", D: "east", A: "west",
    " ": "wait",
  };
  const EVENTS = {
    collision: "The robot tried to move into you.",
    human_blocked: "The robot was in your way.",
    took_intended: "The robot took the object you wanted.",
    delivered_by_human: "You put an object in the box!",
    delivered_by_robot: "The robot put an object in the box.",
    completed: "Every object is in the box!",
    bump: "The robot bumped into a wall.",
  };

  let session = null;
  let state = null;
  let inFlight = false;
  let queued = null;
  let tickKey = null;
  let ticker = null;

  async function call(method, path, body) {
    const init = { method, headers: {} };
    if (body !== undefined) {
      init.headers["Content-Type"] = "application/json";
      init.body = JSON.stringify(body);
    }
    const r = await fetch(path, init);
    let data = null;
    try { data = await r.json(); } catch (e) { data = null; }
    return { status: r.status, data };
  }

  function show(id) {
    for (const s of ["welcome", "play", "done"]) $(s).hidden = s !== id;
  }

  function say(text) {
    $("message").textContent = text;
  }

  function logEvents(events, t) {
    const list = $("events");
    for (const e of events) {
      const li = document.createElement("li");
      li.className = "event event-" + e;
      li.textContent = `step ${t + 1}: ${EVENTS[e] || e}`;
      list.insertBefore(li, list.firstChild);
      while (list.children.length > 8) list.removeChild(list.lastChild);
    }
  }

  function render() {
    if (!state) return;
    window.tandemStudio.state = state;
    $("episode-label").textContent = `Episode ${state.episode + 1} of ${state.episodes}`;
    $("score-label").textContent = `Score ${Math.round(state.score)}`;
    $("step-label").textContent = `Step ${state.t} of at most ${state.horizon}`;
    G.draw($("grid"), state.layout, state.x, state.show_belief ? state.belief : null);
    const panel = $("belief-panel");
    panel.hidden = !state.show_belief;
    if (state.show_belief && state.belief) {
      G.bars($("belief"), state.belief.intentions, G.intentionLabel);
      const types = state.belief.types;
      $("types-block").hidden = !types;
      if (types) G.bars($("types"), types, (n) => n);
    }
  }

  function finish() {
    stopTicker();
    $("completion-code").textContent = state.completion_code || "";
    show("done");
  }

  function episodeOver() {
    stopTicker();
    const over = $("episode-over");
    const complete = state.x.objects.split("").every((s) => s === "b");
    $("over-text").textContent =
      (complete ? "Every object is in the box. " : "Time is up for this episode. ") +
      `Your score: ${Math.round(state.score)}.`;
    $("next").textContent = state.finished ? "Finish" : "Next episode";
    over.hidden = false;
    $("next").focus();
  }

  async function next() {
    $("episode-over").hidden = true;
    if (state.finished) {
      finish();
      return;
    }
    const r = await call("GET", `/api/sessions/${session}`);
    if (r.status === 200) {
      state = r.data.state;
      $("events").replaceChildren();
      say("");
      render();
      startTicker();
    } else {
      say("The server did not answer; trying again.");
      setTimeout(next, 1000);
    }
  }

  async function step(action) {
    if (!state || state.episode_over || !$("episode-over").hidden) return;
    if (inFlight) {
      queued = action;
      return;
    }
    inFlight = true;
    const body = { action, t: state.t, episode: state.episode };
    let r = null;
    for (let attempt = 0; attempt < 8; attempt++) {
      try {
        r = await call("POST", `/api/sessions/${session}/step`, body);
        if (r.status !== 503) break;
      } catch (e) {
        r = null;
      }
      await new Promise((ok) => setTimeout(ok, 250 * (attempt + 1)));
    }
    inFlight = false;
    if (r && r.status === 200) {
      const t = state.t;
      const layout = state.layout;
      state = r.data.state;
      state.layout = state.layout || layout;
      logEvents(r.data.events, t);
      say(r.data.events.map((e) => EVENTS[e] || e).join(" "));
      render();
      if (r.data.done) {
        episodeOver();
        queued = null;
        return;
      }
    } else if (r && r.status === 409) {
      const g = await call("GET", `/api/sessions/${session}`);
      if (g.status === 200) {
        state = g.data.state;
        render();
        if (state.episode_over) episodeOver();
      }
    } else if (r && r.status === 429) {
      // Too fast: this move is dropped.
    } else {
      say((r && r.data && r.data.error) || "The server did not answer. Check your connection.");
    }
    if (queued) {
      const a = queued;
      queued = null;
      step(a);
    }
  }

  function startTicker() {
    stopTicker();
    if (!state || state.step !== "tick" || state.episode_over) return;
    ticker = setInterval(() => {
      const a = tickKey || "wait";
      tickKey = null;
      if (!inFlight) step(a);
    }, state.tick_ms);
  }

  function stopTicker() {
    if (ticker) clearInterval(ticker);
    ticker = null;
  }

  function act(action) {
    if (state && state.step === "tick") tickKey = action;
    else step(action);
  }

  document.addEventListener("keydown", (e) => {
    if ($("play").hidden) return;
    if (!$("episode-over").hidden) {
      if (e.key === "Enter" || e.key === " ") {
        e.preventDefault();
        next();
      }
      return;
    }
    const action = KEYS[e.key];
    if (!action) return;
    e.preventDefault();
    act(action);
  });
  $("pad").addEventListener("click", (e) => {
    const b = e.target.closest("button[data-action]");
    if (b) act(b.dataset.action);
  });
  $("next").addEventListener("click", next);

  $("join").addEventListener("submit", async (e) => {
    e.preventDefault();
    const participant = $("participant").value.trim();
    $("join-error").textContent = "";
    $("start").disabled = true;
    try {
      const r = await call("POST", "/api/sessions", { participant });
      if (r.status !== 200) {
        $("join-error").textContent = (r.data && r.data.error) || `The server said ${r.status}.`;
        return;
      }
      session = r.data.session;
      state = r.data.state;
      show("play");
      if (state.finished) {
        finish();
        return;
      }
      render();
      if (state.episode_over) episodeOver();
      else startTicker();
    } catch (err) {
      $("join-error").textContent = "The server did not answer. Check your connection.";
    } finally {
      $("start").disabled = false;
    }
  });

  window.tandemStudio = { state: null };

  (async function init() {
    const params = new URLSearchParams(window.location.search);
    const given = params.get("participant") || params.get("PROLIFIC_PID");
    if (given) $("participant").value = given;
    try {
      const r = await call("GET", "/api/study");
      if (r.status === 200) {
        document.title = r.data.title;
        $("title").textContent = r.data.title;
        // The server made this HTML from the study's Markdown, with raw HTML escaped.
        $("instructions").innerHTML = r.data.instructions;
      }
    } catch (e) {
      $("join-error").textContent = "The server did not answer.";
    }
    $("participant").focus();
  })();
})();
