// ltlrl show: step through a run. Plain JavaScript, no libraries, no network; the data is in the page.
(function () {
  "use strict";
  var data = JSON.parse(document.getElementById("ltlrl-data").textContent);
  var run = null;           // the run shown (data.runs[k])
  var t = 0;                // the step shown
  var timer = null;         // the play timer
  var centres = null;       // cell "r,c" -> [x, y] in the grid SVG
  var home = [];            // each robot disc's own centre in the grid SVG
  var PLAY = '<svg viewBox="0 0 24 24" width="28" height="28" aria-hidden="true"><path d="M5 3v18l15-9z"/></svg>';
  var PAUSE = '<svg viewBox="0 0 24 24" width="28" height="28" aria-hidden="true">' +
    '<path d="M5 3h5v18H5zM14 3h5v18h-5z"/></svg>';

  function $(id) { return document.getElementById(id); }
  function text(id, s) { $(id).textContent = s; }

  function centreOf(el) {
    var b = el.getBBox();
    return [b.x + b.width / 2, b.y + b.height / 2];
  }

  function measureGrid() {
    if (!data.grid) { return; }
    centres = {};
    var cells = document.querySelectorAll('#grid-pane g[id^="cell-"]');
    for (var k = 0; k < cells.length; k++) {
      var m = /^cell-(\d+)-(\d+)$/.exec(cells[k].id);
      if (m) { centres[m[1] + "," + m[2]] = centreOf(cells[k]); }
    }
    for (var i = 0; i < data.agents.length; i++) {
      var disc = $("robot-" + i);
      home.push(disc ? centreOf(disc) : [0, 0]);
    }
  }

  function moveRobots(step) {
    for (var i = 0; i < data.agents.length; i++) {
      var p = step.positions[i];
      var c = centres[p[0] + "," + p[1]];
      var dx = c[0] - home[i][0], dy = c[1] - home[i][1];
      var move = "translate(" + dx.toFixed(2) + "px, " + dy.toFixed(2) + "px)";
      var parts = [$("robot-" + i), $("robot-" + i + "-label")];
      for (var k = 0; k < parts.length; k++) {
        if (parts[k]) { parts[k].style.transform = move; parts[k].setAttribute("data-cell", p[0] + "," + p[1]); }
      }
    }
  }

  function highlightAutomaton(step, wrapped) {
    var prefix = data.automaton.prefix;
    var nodes = document.querySelectorAll("#aut-pane .node");
    for (var k = 0; k < nodes.length; k++) { nodes[k].classList.remove("current", "stuck"); }
    var edges = document.querySelectorAll("#aut-pane .edge");
    for (k = 0; k < edges.length; k++) { edges[k].classList.remove("taken"); }
    for (k = 0; k < step.states.length; k++) {
      var n = $(prefix + "q" + step.states[k]);
      if (n) { n.classList.add("current"); }
    }
    if (step.states.length === 0 && t > 0) {  // the run dies here: mark where it was, in vermillion
      var before = run.steps[t - 1].states;
      for (k = 0; k < before.length; k++) {
        var b = $(prefix + "q" + before[k]);
        if (b) { b.classList.add("stuck"); }
      }
    }
    var taken = wrapped ? run.back_edges : step.edges;  // back into the cycle: the edges from the last step
    for (k = 0; k < taken.length; k++) {
      var e = $(prefix + "e" + taken[k]);
      if (e) { e.classList.add("taken"); }
    }
  }

  function show(k, wrapped) {
    var n = run.steps.length;
    t = Math.max(0, Math.min(n - 1, k));
    var step = run.steps[t];
    text("time", "t = " + step.t + " of " + (n - 1));
    var note = "";
    if (run.loop !== null && t >= run.loop) {
      note = "↻ in the cycle t=" + run.steps[run.loop].t + "…" + run.steps[n - 1].t + ", repeated forever";
    } else if (run.run_loop !== null && run.run_loop !== run.loop && t >= run.run_loop) {
      note = "↻ the robots repeat from t=" + run.steps[run.run_loop].t + "; the automaton settles at t=" +
        run.steps[run.loop].t;
    }
    text("loopnote", note);
    text("letter", step.letter);
    var st = step.states.length === 0 ? (t > 0 && run.steps[t - 1].states.length ?
        "none: no edge from q = " + run.steps[t - 1].states.join(", ") + " allows " + step.letter + " ✗" :
        "none: no run of the automaton can read this letter") :
      (step.states.length === 1 ? "q = " + step.states[0] : "q ∈ {" + step.states.join(", ") + "}");
    if (step.level !== null && step.states.length) { st += "   (level " + step.level + ")"; }
    if (step.accepting) { st += "   accepting"; }
    text("state", st);
    if (data.grid) {
      var items = $("robots").children;
      for (var i = 0; i < items.length; i++) {
        var p = step.positions[i], opt = step.options[i];
        items[i].querySelector(".where").textContent = "(" + p[0] + ", " + p[1] + ")";
        items[i].querySelector(".what").textContent = opt === null ? "idle" : opt;
      }
      moveRobots(step);
      var marks = document.querySelectorAll('#grid-pane g[id^="mark-"]');
      var looping = run.bad_loop && run.run_loop !== null && t >= run.run_loop;  // the violating loop: ↻
      for (i = 0; i < marks.length; i++) { marks[i].classList.toggle("active", run.bad === t || looping); }
    }
    var inv = $("invariants").children;
    for (i = 0; i < inv.length; i++) {
      var broken = step.violations.indexOf(inv[i].getAttribute("data-prop")) >= 0;
      inv[i].className = broken ? "broken" : "ok";
      inv[i].querySelector(".mark").textContent = broken ? "✗" : "✓";
    }
    var fail = $("failure");
    if (run.bad === t) { fail.hidden = false; fail.textContent = "✗ " + run.bad_text; }
    else if (run.bad_loop && run.loop !== null && t >= run.loop) { fail.hidden = false; fail.textContent = "✗ " + run.bad_text; }
    else { fail.hidden = true; fail.textContent = ""; }
    highlightAutomaton(step, wrapped === true);
    $("slider").value = String(t);
    var chips = $("timeline").children;
    for (i = 0; i < chips.length; i++) {
      chips[i].classList.toggle("now", i === t);
      chips[i].setAttribute("aria-current", i === t ? "step" : "false");
    }
    var status = document.querySelectorAll(".zoom-status");
    for (i = 0; i < status.length; i++) { status[i].textContent = "t = " + step.t + " · letter " + step.letter; }
    document.body.setAttribute("data-step", String(t));
  }

  function zoom(pane, on) {  // one picture over the whole window; the page keeps stepping under it
    var panes = document.querySelectorAll(".pane");
    for (var k = 0; k < panes.length; k++) {
      var z = on && panes[k] === pane;
      panes[k].classList.toggle("zoomed", z);
      panes[k].querySelector("button.zoom").setAttribute("aria-pressed", z ? "true" : "false");
      panes[k].querySelector("button.zoom").textContent = z ? "✕ close (Esc)" : "⤢ enlarge";
    }
    document.body.classList.toggle("has-zoom", on);
  }

  function next() {
    if (t + 1 < run.steps.length) { show(t + 1); }
    else if (run.loop !== null) { show(run.loop, true); }   // the lasso goes round its cycle forever
    else { pause(); }
  }
  function prev() { show(t - 1); }
  function play() {
    if (timer !== null) { return; }
    timer = window.setInterval(next, data.interval_ms);
    $("play").innerHTML = PAUSE; $("play").setAttribute("aria-label", "pause");
    document.body.setAttribute("data-playing", "true");
  }
  function pause() {
    if (timer !== null) { window.clearInterval(timer); timer = null; }
    $("play").innerHTML = PLAY; $("play").setAttribute("aria-label", "play");
    document.body.setAttribute("data-playing", "false");
  }

  function buildTimeline() {
    var ol = $("timeline");
    ol.textContent = "";
    run.steps.forEach(function (step, k) {
      var li = document.createElement("li");
      li.textContent = (run.bad === k ? "✗" : "") + step.t;
      var first = run.run_loop !== null ? Math.min(run.run_loop, run.loop) : run.loop;
      if (run.loop !== null && k >= first) {  // the robots' cycle (its later rounds, while the automaton settles)
        li.classList.add("cycle");
        if (run.bad_loop) { li.classList.add("violating"); }
        if (k === run.loop) { li.textContent = "↻" + li.textContent; }
      }
      if (run.bad === k) { li.classList.add("bad"); }
      li.title = "t = " + step.t + ": " + step.letter;
      li.addEventListener("click", function () { pause(); show(k); });
      ol.appendChild(li);
    });
    $("slider").max = String(run.steps.length - 1);
  }

  function choose(k) {
    pause();
    run = data.runs[k];
    var buttons = document.querySelectorAll("#runs button");
    for (var i = 0; i < buttons.length; i++) { buttons[i].setAttribute("aria-pressed", i === k ? "true" : "false"); }
    var v = $("verdict");
    v.className = run.verdict;
    v.textContent = run.verdict_text;
    buildTimeline();
    show(0);
  }

  function init() {
    measureGrid();
    $("play").addEventListener("click", function () { if (timer === null) { play(); } else { pause(); } });
    $("next").addEventListener("click", function () { pause(); next(); });
    $("prev").addEventListener("click", function () { pause(); prev(); });
    $("first").addEventListener("click", function () { pause(); show(0); });
    $("last").addEventListener("click", function () { pause(); show(run.steps.length - 1); });
    $("slider").addEventListener("input", function () { pause(); show(parseInt(this.value, 10)); });
    document.addEventListener("keydown", function (ev) {
      var target = ev.target || {};
      if (target.tagName === "BUTTON" && (ev.key === " " || ev.key === "Enter")) { return; }  // its own click
      if (target.tagName === "INPUT" && (ev.key === "ArrowLeft" || ev.key === "ArrowRight")) {
        ev.preventDefault();  // the slider would move too: one step per key press
      }
      if (ev.key === "ArrowRight") { pause(); next(); }
      else if (ev.key === "ArrowLeft") { pause(); prev(); }
      else if (ev.key === " " || ev.key === "k") { ev.preventDefault(); if (timer === null) { play(); } else { pause(); } }
      else if (ev.key === "Home") { pause(); show(0); }
      else if (ev.key === "End") { pause(); show(run.steps.length - 1); }
      else if (ev.key === "Escape") { zoom(null, false); }
      else { return; }
    });
    var zooms = document.querySelectorAll(".pane button.zoom");
    for (var z = 0; z < zooms.length; z++) {
      zooms[z].addEventListener("click", function () {
        var pane = this.closest(".pane");
        zoom(pane, !pane.classList.contains("zoomed"));
      });
    }
    var buttons = document.querySelectorAll("#runs button");
    for (var i = 0; i < buttons.length; i++) {
      (function (k) { buttons[k].addEventListener("click", function () { choose(k); }); })(i);
    }
    choose(0);
    document.body.setAttribute("data-ready", "true");
  }

  if (document.readyState === "loading") { document.addEventListener("DOMContentLoaded", init); }
  else { init(); }
})();
