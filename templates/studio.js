// The studio's few behaviours: select, view large, rank by keys or clicks, keep, breed and watch it.
"use strict";
(() => {
  const token = document.querySelector('meta[name="studio-token"]').content;
  const body = document.body;
  const messages = document.getElementById("messages");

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

  // -- the grid ---------------------------------------------------------------------------------
  const cards = Array.from(document.querySelectorAll(".card"));
  const large = document.getElementById("large");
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
    document.getElementById("large-picture").src = card.dataset.src || "";
    const link = document.getElementById("large-id");
    link.textContent = card.dataset.id;
    link.href = "/genome/" + card.dataset.id;
    document.getElementById("large-rank").textContent = card.dataset.userRank;
    document.getElementById("large-scores").textContent = card.querySelector(".scores").textContent;
    large.hidden = false;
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
    large.addEventListener("click", () => { large.hidden = true; });
    document.addEventListener("keydown", (event) => {
      if (event.target.closest("input, select, textarea") || event.altKey || event.metaKey) return;
      if (event.ctrlKey && event.key !== "z") return;
      const card = cards[selected];
      const placeKey = placeOfKey(event);
      if (!card) return;
      const step = large.hidden ? columns() : 1;
      if (event.key === "ArrowRight") select(selected + 1);
      else if (event.key === "ArrowLeft") select(selected - 1);
      else if (event.key === "ArrowDown") select(selected + step);
      else if (event.key === "ArrowUp") select(selected - step);
      else if (event.key === "Enter") showLarge();
      else if (event.key === "Escape") large.hidden = true;
      else if (body.dataset.editable !== undefined && placeKey !== null) place(card, placeKey);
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

  async function watch() {
    const response = await fetch("/breed/state", {credentials: "same-origin"});
    const state = await response.json();
    status.textContent = describe(state);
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
