// The studio's steering levers: more like this, breed a chosen pair, lock a gene, sweep one, pick
// from a sweep, open a genome code. Each lever is a generation of its own, rendered in the background;
// the page follows the step and opens its result.
"use strict";
(() => {
  const token = document.querySelector('meta[name="studio-token"]').content;
  const messages = document.getElementById("messages");
  const status = document.getElementById("breed-status");

  async function post(url, data) {
    const response = await fetch(url, {
      method: "POST", credentials: "same-origin",
      headers: {"Content-Type": "application/json", "X-Studio-Token": token},
      body: JSON.stringify(data || {}),
    });
    try { return await response.json(); } catch (e) { return {error: ["terravolve: error: " + response.status]}; }
  }

  function showErrors(lines) {
    messages.replaceChildren(...(lines || []).map((line) => {
      const p = document.createElement("p");
      p.className = "problem";
      p.textContent = line;
      return p;
    }));
  }

  async function follow(serial) {
    const state = await (await fetch("/breed/state", {credentials: "same-origin"})).json();
    if (state.running) {
      status.textContent = state.generation === null ? "steering: starting" :
        `steering: generation ${state.generation}: ${state.done} of ${state.total} pictures`;
      setTimeout(() => follow(serial), 500);
      return;
    }
    status.textContent = state.error.length ? "failed" : "";
    if (state.serial !== serial) return;
    if (state.error.length) showErrors(state.error);
    else if (state.opens) location.href = state.opens;
  }

  async function steer(data) {
    const answer = await post("/steer", data);
    if (answer.error && answer.error.length) { showErrors(answer.error); return; }
    showErrors([]);
    status.dataset.serial = String(answer.serial);
    follow(answer.serial);
  }

  function shown(rangeId, outputId) {
    const range = document.getElementById(rangeId);
    const output = document.getElementById(outputId);
    if (!range || !output) return range;
    range.addEventListener("input", () => { output.textContent = Number(range.value).toFixed(2); });
    return range;
  }

  // -- a genome's page: more like this, locks, sweeps -------------------------------------------
  const panel = document.getElementById("steer");
  const strength = shown("children-strength", "children-strength-shown");
  const more = document.getElementById("more-like-this");
  if (panel && more) {
    more.addEventListener("click", () => steer({
      kind: "children", id: panel.dataset.id,
      count: Number(document.getElementById("children-count").value), strength: Number(strength.value),
    }));
  }
  document.querySelectorAll("#genes input.lock").forEach((box) => {
    box.addEventListener("change", async () => {
      const answer = await post("/locks", {gene: box.dataset.gene, locked: box.checked});
      showErrors(answer.error);
      if (answer.error && answer.error.length) { box.checked = !box.checked; return; }
      document.querySelectorAll("#genes input.lock").forEach((other) => {
        other.checked = answer.locked.includes(other.dataset.gene);
      });
    });
  });
  document.querySelectorAll("#genes button.sweep").forEach((button) => {
    button.addEventListener("click", () => steer({
      kind: "sweep", id: document.getElementById("genes").dataset.id, gene: button.dataset.gene,
      steps: Number(document.getElementById("sweep-steps").value),
    }));
  });

  // -- a chosen pair: the compare page's two, or two marked favourites ---------------------------
  const cross = document.getElementById("cross");
  const mix = shown("cross-mix", "cross-mix-shown");
  const crossButton = document.getElementById("cross-pair");
  if (cross && crossButton) {
    crossButton.addEventListener("click", () => {
      let pair = [cross.dataset.a, cross.dataset.b];
      if (!cross.dataset.a) {
        pair = Array.from(document.querySelectorAll("input.pair-mark:checked")).map((box) => box.value);
        if (pair.length !== 2) { showErrors([`mark two favourites to breed (${pair.length} marked)`]); return; }
      }
      steer({kind: "cross", a: pair[0], b: pair[1], mix: Number(mix.value),
             count: Number(document.getElementById("cross-count").value)});
    });
  }

  // -- a sweep's row: pick one (ranked first, kept in the next generation, the rest bred on) --
  document.querySelectorAll(".sweep-row button.pick").forEach((button) => {
    button.addEventListener("click", () => {
      document.querySelectorAll(".sweep-cell").forEach((cell) => {
        cell.classList.toggle("picked", cell.dataset.id === button.dataset.id);
      });
      steer({kind: "pick", id: button.dataset.id});
    });
  });

  // -- a genome code someone sent -----------------------------------------------------------------
  const codeForm = document.getElementById("open-code");
  if (codeForm) {
    codeForm.addEventListener("submit", (event) => {
      event.preventDefault();
      steer({kind: "code", code: document.getElementById("code-text").value});
    });
  }
})();
