// The studio's few behaviours: select, view large, rank by keys or clicks, keep, breed and watch it.
"use strict";
(() => {
  const token = document.querySelector('meta[name="studio-token"]').content;
  const body = document.body;
  const messages = document.getElementById("messages");

  // the address with the token (as `terravolve studio` printed it) is shown as the page's own, so
  // the token stays out of the address bar and the history (the cookie carries it from here)
  const query = new URLSearchParams(location.search);
  if (query.has("token")) {
    query.delete("token");
    const own = location.pathname === "/" && body.dataset.generation !== undefined
      ? `/generation/${body.dataset.generation}` : location.pathname;
    history.replaceState(history.state, "", own + (query.toString() ? `?${query}` : "") + location.hash);
  }

  async function post(url, data) {
    const response = await fetch(url, {
      method: "POST", credentials: "same-origin",
      headers: {"Content-Type": "application/json", "X-Studio-Token": token},
      body: JSON.stringify(data || {}),
    });
    let answer = {};
    try { answer = await response.json(); } catch (e) { answer = {error: ["terravolve: error: " + response.status]}; }
    return answer;
  }

  function showErrors(lines) {
    messages.replaceChildren(...(lines || []).map((line) => {
      const p = document.createElement("p");
      p.className = "problem";
      p.textContent = line;
      return p;
    }));
  }


  // -- the large view and comparisons: pictures that fill their frame, zoomed and panned -------------
  // A View lays out one or more pictures (each in its .stage) on one state: the zoom (1: the picture
  // fits its stage), and the point of the picture at the stage's centre, as fractions of its width
  // and height, so pictures of different sizes side by side show the same spot. Drafts are scaled
  // with crisp pixels (what the measures score), final pictures smoothly.
  const MAX_ZOOM = 32;

  class View {
    constructor(stages) {
      this.stages = stages;
      this.zoom = 1;
      this.cx = 0.5;
      this.cy = 0.5;
      this.moved = false;
      stages.forEach((stage) => this.watch(stage));
      window.addEventListener("resize", () => this.layout());
      document.addEventListener("fullscreenchange", () => this.layout());
    }

    picture(stage) { return stage.querySelector("img"); }

    // the picture's size in the stage at this zoom, and the stage's
    sizes(stage) {
      const img = this.picture(stage);
      const width = stage.clientWidth, height = stage.clientHeight;
      const natural = [img.naturalWidth || 4, img.naturalHeight || 3];
      const fit = Math.min(width / natural[0], height / natural[1]);
      return {width, height, w: natural[0] * fit * this.zoom, h: natural[1] * fit * this.zoom};
    }

    // keeps the picture over the stage: no empty band beside a picture larger than its frame
    clamp() {
      const stage = this.stages.find((s) => s.clientWidth > 0);
      if (!stage) return;
      const {width, height, w, h} = this.sizes(stage);
      const limit = (c, frame, size) => size <= frame ? 0.5 : Math.min(1 - frame / 2 / size, Math.max(frame / 2 / size, c));
      this.cx = limit(this.cx, width, w);
      this.cy = limit(this.cy, height, h);
    }

    layout() {
      this.clamp();
      this.stages.forEach((stage) => {
        const img = this.picture(stage);
        const {width, height, w, h} = this.sizes(stage);
        img.style.width = `${w}px`;
        img.style.height = `${h}px`;
        img.style.left = `${width / 2 - this.cx * w}px`;
        img.style.top = `${height / 2 - this.cy * h}px`;
        img.classList.toggle("crisp", img.dataset.quality !== "final");
        stage.dataset.zoom = this.zoom.toFixed(3);
        stage.dataset.centre = `${this.cx.toFixed(4)} ${this.cy.toFixed(4)}`;
      });
    }

    // zoom by ``factor`` keeping the point at (fx, fy) of the picture where it is on the screen
    zoomBy(factor, fx = this.cx, fy = this.cy) {
      const zoom = Math.min(MAX_ZOOM, Math.max(1, this.zoom * factor));
      const applied = zoom / this.zoom;
      this.cx = fx - (fx - this.cx) / applied;
      this.cy = fy - (fy - this.cy) / applied;
      this.zoom = zoom;
      this.layout();
    }

    fit() { this.zoom = 1; this.cx = 0.5; this.cy = 0.5; this.layout(); }

    watch(stage) {
      this.picture(stage).addEventListener("load", () => this.layout());
      stage.addEventListener("wheel", (event) => {
        event.preventDefault();
        const {width, height, w, h} = this.sizes(stage);
        const box = stage.getBoundingClientRect();
        const fx = this.cx + (event.clientX - box.left - width / 2) / w;
        const fy = this.cy + (event.clientY - box.top - height / 2) / h;
        this.zoomBy(Math.exp(-event.deltaY * 0.002), fx, fy);
      }, {passive: false});
      let from = null;
      stage.addEventListener("pointerdown", (event) => {
        if (event.button !== 0) return;
        from = [event.clientX, event.clientY];
        this.moved = false;
        stage.setPointerCapture(event.pointerId);
      });
      stage.addEventListener("pointermove", (event) => {
        if (from === null) return;
        const {w, h} = this.sizes(stage);
        const dx = event.clientX - from[0], dy = event.clientY - from[1];
        if (Math.abs(dx) + Math.abs(dy) > 2) this.moved = true;
        from = [event.clientX, event.clientY];
        this.cx -= dx / w;
        this.cy -= dy / h;
        this.layout();
      });
      const end = () => { from = null; };
      stage.addEventListener("pointerup", end);
      stage.addEventListener("pointercancel", end);
    }

    // the keys every view takes: + - zoom, Home fits; true when the key was one of them
    key(event) {
      if (event.key === "+" || event.key === "=") this.zoomBy(1.25);
      else if (event.key === "-" || event.key === "_") this.zoomBy(0.8);
      else if (event.key === "Home") this.fit();
      else return false;
      return true;
    }
  }

  function toggleFullscreen(element) {
    if (document.fullscreenElement) document.exitFullscreen();
    else if (element.requestFullscreen) element.requestFullscreen().catch(() => {});
  }

  // -- every key: the ? overlay ------------------------------------------------------------------
  const keys = document.getElementById("keys");
  function showKeys(shown) { keys.hidden = !shown; }
  document.getElementById("keys-open").addEventListener("click", () => showKeys(keys.hidden));
  keys.addEventListener("click", (event) => { if (event.target === keys) showKeys(false); });
  document.addEventListener("keydown", (event) => {
    if (event.target.closest("input, select, textarea")) return;
    if (event.key === "?") { showKeys(keys.hidden); event.preventDefault(); event.stopImmediatePropagation(); }
    else if (!keys.hidden && event.key === "Escape") { showKeys(false); event.preventDefault(); event.stopImmediatePropagation(); }
  }, true);

  // -- the large view over a page (the grid's, a genome's, the keepers') ---------------------------
  const large = document.getElementById("large");
  const largeView = large ? new View([document.getElementById("large-stage")]) : null;

  function openLarge(src, quality, id, rank, scores) {
    const img = document.getElementById("large-picture");
    img.dataset.quality = quality || "";
    if (img.getAttribute("src") !== src) img.src = src || "";
    const link = document.getElementById("large-id");
    link.textContent = id;
    link.href = "/genome/" + id;
    document.getElementById("large-rank").textContent = rank || "";
    document.getElementById("large-scores").textContent = scores || "";
    large.hidden = false;
    largeView.layout();
  }

  function closeLarge() {
    if (document.fullscreenElement) document.exitFullscreen();
    large.hidden = true;
  }

  if (large) {
    large.addEventListener("click", (event) => {
      if (event.target.closest("a") || largeView.moved) { largeView.moved = false; return; }
      closeLarge();
    });
  }

  // keys of the large view shown (and, outside the grid, Enter to open a page's picture)
  function largeKey(event) {
    if (!large || large.hidden) return false;
    if (event.key === "f") toggleFullscreen(large);
    else if (event.key === "Escape") closeLarge();
    else return largeView.key(event);
    return true;
  }

  // -- the grid ---------------------------------------------------------------------------------
  const cards = Array.from(document.querySelectorAll("#grid .card"));
  let selected = cards.length ? 0 : -1;
  let compareMark = null;

  function select(index) {
    if (!cards.length) return;
    selected = (index + cards.length) % cards.length;
    cards.forEach((card, i) => card.classList.toggle("selected", i === selected));
    cards[selected].scrollIntoView({block: "nearest"});
    if (!large.hidden) showLarge();
  }

  function showLarge() {
    const card = cards[selected];
    if (!card.dataset.src) return;
    openLarge(card.dataset.src, card.dataset.quality, card.dataset.id, card.dataset.userRank,
              card.querySelector(".scores").textContent);
  }

  function columns() {
    if (cards.length < 2) return 1;
    const top = cards[0].offsetTop;
    const n = cards.findIndex((card) => card.offsetTop !== top);
    return n < 0 ? cards.length : n;
  }

  function showRanks(user) {
    cards.forEach((card) => {
      const rank = user[card.dataset.id] || "";
      card.dataset.userRank = rank;
      card.querySelector(".user-rank").textContent = rank;
      card.classList.toggle("by-user", rank !== "");
    });
    if (!large.hidden) showLarge();
  }

  async function rank(action, id, place) {
    const answer = await post(`/generation/${body.dataset.generation}/rank`, {action, id, place});
    showErrors(answer.error);
    if (answer.user) showRanks(answer.user);
  }

  function place(card, n) {
    if (n === 0) rank("remove", card.dataset.id);
    else rank("place", card.dataset.id, n);
  }

  // The place a key gives: 1-9 (0 takes out), Shift+0-9 for 10-19; null for other keys.
  // By the key's position (event.code), so Shift+1 is 11 whatever the layout prints there.
  function placeOfKey(event) {
    const match = /^(?:Digit|Numpad)([0-9])$/.exec(event.code || "");
    if (!match) return /^[0-9]$/.test(event.key) ? Number(event.key) : null;
    return (event.shiftKey ? 10 : 0) + Number(match[1]);
  }

  // -- favourites -------------------------------------------------------------------------------
  function showKept(holder, kept) {
    holder.classList.toggle("kept", kept);
    if (kept) holder.dataset.kept = ""; else delete holder.dataset.kept;
    holder.querySelectorAll("button.keep").forEach((button) => {
      button.setAttribute("aria-pressed", String(kept));
      button.textContent = button.textContent.replace(/[♥♡]/, kept ? "♥" : "♡").replace(/ (keep|kept)$/, kept ? " kept" : " keep");
    });
  }

  async function toggleKeep(holder) {
    const answer = await post("/keep", {id: holder.dataset.id, keep: holder.dataset.kept === undefined});
    showErrors(answer.error);
    if (answer.error && answer.error.length) return;
    showKept(holder, answer.kept);
  }

  document.querySelectorAll("[data-id] button.keep").forEach((button) => {
    button.addEventListener("click", (event) => {
      event.stopPropagation();
      toggleKeep(button.closest("[data-id]"));
    });
  });
  const keeping = document.querySelector(".keeping");
  if (keeping) {
    document.addEventListener("keydown", (event) => {
      if (event.key !== "k" || event.target.closest("input, select, textarea") || event.ctrlKey || event.altKey || event.metaKey) return;
      toggleKeep(keeping);
      event.preventDefault();
    });
  }

  if (body.dataset.page === "generation") {
    select(0);
    cards.forEach((card, i) => {
      card.addEventListener("click", (event) => {
        const button = event.target.closest("button[data-place]");
        if (button) { select(i); place(card, Number(button.dataset.place)); return; }
        if (event.target.closest("a")) return;
        select(i);
        showLarge();
      });
    });
    document.addEventListener("keydown", (event) => {
      if (event.target.closest("input, select, textarea") || event.altKey || event.metaKey) return;
      if (event.ctrlKey && event.key !== "z") return;
      const card = cards[selected];
      const placeKey = placeOfKey(event);
      if (!card) return;
      const step = large.hidden ? columns() : 1;
      if (!event.ctrlKey && largeKey(event)) { event.preventDefault(); return; }
      if (event.key === "f") { showLarge(); toggleFullscreen(large); }
      else if (event.key === "ArrowRight") select(selected + 1);
      else if (event.key === "ArrowLeft") select(selected - 1);
      else if (event.key === "ArrowDown") select(selected + step);
      else if (event.key === "ArrowUp") select(selected - step);
      else if (event.key === "Enter") showLarge();
      else if (body.dataset.editable !== undefined && placeKey !== null && !event.ctrlKey) place(card, placeKey);
      else if (event.key === "k") toggleKeep(card);
      else if (body.dataset.editable !== undefined && (event.key === "u" || (event.ctrlKey && event.key === "z"))) rank("undo");
      else if (event.key === "g") location.href = "/genome/" + card.dataset.id;
      else if (event.key === "c") {
        if (compareMark && compareMark !== card) {
          location.href = `/compare?a=${compareMark.dataset.id}&b=${card.dataset.id}`;
        } else {
          card.classList.toggle("compare-mark");
          compareMark = card.classList.contains("compare-mark") ? card : null;
        }
      } else return;
      event.preventDefault();
    });
  }


  // -- a comparison: both sides zoomed and panned together; a genome's picture; the keepers' exports --
  const compare = document.getElementById("compare");
  if (compare) {
    const view = new View(Array.from(compare.querySelectorAll(".stage")));
    view.layout();
    document.addEventListener("keydown", (event) => {
      if (event.target.closest("input, select, textarea") || event.ctrlKey || event.altKey || event.metaKey) return;
      if (event.key === "f") toggleFullscreen(compare);
      else if (!view.key(event)) return;
      event.preventDefault();
    });
  }
  const genomePicture = document.getElementById("genome-picture");
  const openers = genomePicture ? [genomePicture] : Array.from(document.querySelectorAll("a.export-view"));
  openers.forEach((opener) => opener.addEventListener("click", (event) => {
    event.preventDefault();
    openLarge(opener.dataset.src, opener.dataset.quality, opener.dataset.id, "", opener.textContent);
  }));
  if (large && body.dataset.page !== "generation") {
    document.addEventListener("keydown", (event) => {
      if (event.target.closest("input, select, textarea") || event.ctrlKey || event.altKey || event.metaKey) return;
      if (largeKey(event)) event.preventDefault();
      else if (genomePicture && (event.key === "Enter" || event.key === "f")) {
        genomePicture.click();
        if (event.key === "f") toggleFullscreen(large);
        event.preventDefault();
      }
    });
  }

  // -- the agreement line, asked for once the page is shown (it fits taste models) -------------------
  const agreementLine = document.getElementById("agreement");
  if (agreementLine) {
    window.addEventListener("load", async () => {
      const response = await fetch(agreementLine.dataset.src, {credentials: "same-origin"});
      if (!response.ok) return;
      const answer = await response.json();
      if (answer.line) { agreementLine.textContent = answer.line; agreementLine.hidden = false; }
    });
  }

  // -- breeding ---------------------------------------------------------------------------------
  const status = document.getElementById("breed-status");
  const stopButton = document.getElementById("breed-stop");
  let serial = Number(status.dataset.serial);

  function describe(state) {
    if (state.running) {
      const what = {autopilot: "autopilot", export: "rendering the final picture"}[state.kind] || "breeding";
      const where = state.generation === null ? "starting" :
        (state.kind === "export" ? `${state.done} of ${state.total}` :
          `generation ${state.generation}: ${state.done} of ${state.total} pictures`);
      return `${what}${state.stopping ? " (stopping)" : ""}: ${where}`;
    }
    return state.error.length ? "failed" : "";
  }

  // Ranks are frozen (the buttons disabled) while a breed runs from this generation or an earlier one.
  function showFrozen(state) {
    const number = Number(body.dataset.generation);
    const frozen = state.running && state.frozen !== null && body.dataset.generation !== undefined && number >= state.frozen;
    if (frozen) body.dataset.frozen = String(state.frozen); else delete body.dataset.frozen;
    document.querySelectorAll(".rank-buttons button").forEach((button) => { button.disabled = frozen; });
    const note = document.getElementById("frozen-note");
    if (note) note.hidden = !frozen;
  }

  // The pictures of the generation being rendered, each as soon as its file is there.
  const breeding = document.getElementById("breeding");
  const strip = document.getElementById("breeding-pictures");
  function showRendered(state) {
    const pictures = state.pictures || [];
    breeding.hidden = !(state.running && state.kind !== "export");
    if (breeding.hidden) return;
    document.getElementById("breeding-title").textContent = state.generation === null && !pictures.length
      ? "Breeding: the new generation's pictures show here as they are rendered."
      : `Generation ${state.generation === null ? "" : state.generation + ", "}rendered so far: ${pictures.length}` +
        (state.total ? ` of ${state.total}` : "");
    const shown = new Map(Array.from(strip.children).map((item) => [item.dataset.id, item]));
    if (pictures.length && Array.from(shown.keys()).some((id) => !pictures.find((p) => p.id === id))) {
      strip.replaceChildren();  // a new generation (the autopilot's next): start the strip again
      shown.clear();
    }
    pictures.forEach((picture) => {
      let item = shown.get(picture.id);
      if (!item) {
        item = document.createElement("li");
        item.id = "rendered-" + picture.id;
        item.dataset.id = picture.id;
        item.append(document.createElement("img"), document.createElement("span"));
        item.querySelector("span").textContent = picture.id;
        strip.append(item);
      }
      const img = item.querySelector("img");
      if (img.getAttribute("src") !== picture.src) { img.src = picture.src; img.alt = picture.id; }
    });
  }

  async function watch() {
    const response = await fetch("/breed/state", {credentials: "same-origin"});
    const state = await response.json();
    status.textContent = describe(state);
    showFrozen(state);
    showRendered(state);
    stopButton.hidden = !(state.running && state.kind === "autopilot");
    if (state.running) { setTimeout(watch, 500); return; }
    if (state.serial !== serial) {
      serial = state.serial;
      if (state.error.length) showErrors(state.error);
      else if (state.opens) location.href = state.opens;
    }
  }

  async function start(data) {
    const answer = await post("/breed", data);
    if (answer.error && answer.error.length) { showErrors(answer.error); return; }
    showErrors([]);
    watch();
  }

  document.getElementById("breed-next").addEventListener("click", () => start({kind: "next"}));
  document.getElementById("autopilot-start").addEventListener("click", () => start({
    kind: "autopilot",
    generations: Number(document.getElementById("autopilot-generations").value),
    measure: document.getElementById("autopilot-measure").value,
  }));
  const exportButton = document.querySelector("button.export-final");
  if (exportButton) exportButton.addEventListener("click", () => start({kind: "export", id: keeping.dataset.id}));
  stopButton.addEventListener("click", async () => { status.textContent = describe(await post("/breed/stop")); });
  if (status.dataset.running !== undefined) watch();
})();
