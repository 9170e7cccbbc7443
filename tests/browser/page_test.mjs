// The web page in a real browser: Debian's chromium driven by playwright-core
// loads the page of a real tessera-server, uploads the demo scene and probe,
// submits a job, sees at least two preview updates and the final image, and
// saves a screenshot under the build tree.
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtempSync, mkdirSync, readFileSync, writeFileSync } from "node:fs";
import { createServer } from "node:net";
import { join } from "node:path";
import { chromium } from "playwright-core";

const bin = process.env.TESSERA_BIN_DIR;
const scenes = process.env.TESSERA_SCENES_DIR;
const tmpRoot = process.env.TESSERA_TEST_TMP || "/tmp";
const chromiumFlags = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync"];

function freePort() {
  return new Promise((resolve) => {
    const s = createServer();
    s.listen(0, "127.0.0.1", () => { const { port } = s.address(); s.close(() => resolve(port)); });
  });
}

async function startServer(extraArgs = []) {
  mkdirSync(tmpRoot, { recursive: true });
  const data = mkdtempSync(join(tmpRoot, "browser-data-"));
  const port = await freePort();
  const proc = spawn(join(bin, "tessera-server"), ["--listen", `127.0.0.1:${port}`, "--data", data, "--workers", "1", ...extraArgs],
                     { stdio: ["ignore", "inherit", "inherit"] });
  const url = `http://127.0.0.1:${port}`;
  for (let i = 0; i < 100; ++i) {
    try { if ((await fetch(url + "/healthz")).ok) return { proc, url }; } catch (e) { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
  proc.kill("SIGKILL");
  throw new Error("tessera-server did not start");
}

// A fresh server (one local worker) and a Chromium page; both go when `body` ends.
// Playwright's waitForFunction evaluates its predicate with eval, which the
// page's Content-Security-Policy refuses: these tests bypass the policy, and
// "the page works under its Content-Security-Policy" runs it enforced.
async function onPage(body, viewport = { width: 1200, height: 1000 }, { serverArgs = [], bypassCSP = true } = {}) {
  const { proc, url } = await startServer(serverArgs);
  const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args: chromiumFlags, headless: true });
  try {
    await body(await browser.newPage({ viewport, bypassCSP }), url);
  } finally {
    await browser.close();
    proc.kill("SIGTERM");
  }
}

test("the page uploads, renders, streams previews and shows the final image", async () => {
  await onPage(async (page, url) => {
    const consoleErrors = [];
    page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
    await page.goto(url + "/");
    assert.equal(await page.title(), "Tessera");

    await page.setInputFiles("#files", [join(scenes, "probe_scene.glb"), join(scenes, "sky.hdr")]);
    await page.waitForFunction(() => document.getElementById("scene-id").textContent !== "none" &&
                                     document.getElementById("probe-id").textContent !== "none", null, { timeout: 30000 });
    assert.match(await page.textContent("#scene-info"), /triangles/);
    assert.match(await page.textContent("#probe-info"), /256×128 latlong/);

    await page.fill("input[name=width]", "96");
    await page.fill("input[name=height]", "72");
    await page.fill("input[name=spp]", "64");
    // Record every preview pass the page displays.
    await page.evaluate(() => {
      window.__passes = new Set();
      new MutationObserver(() => {
        for (const img of document.querySelectorAll(".previews img"))
          img.addEventListener("load", () => window.__passes.add(img.dataset.pass), { once: true });
      }).observe(document.getElementById("previews"), { subtree: true, childList: true, attributes: true });
    });
    await page.click("#submit-job");
    await page.waitForFunction(() => {
      const row = document.querySelector("#job-rows tr");
      return row && /^done/.test(row.children[1].textContent);
    }, null, { timeout: 120000 });
    await page.waitForFunction(() => {
      const img = document.querySelector(".previews img");
      return img && img.complete && img.naturalWidth === 96 && window.__passes.size >= 2;
    }, null, { timeout: 30000 });
    const passes = await page.evaluate(() => Array.from(window.__passes));
    assert.ok(passes.length >= 2, `expected at least two preview updates, saw passes ${passes}`);
    const size = await page.evaluate(() => { const i = document.querySelector(".previews img"); return [i.naturalWidth, i.naturalHeight]; });
    assert.deepEqual(size, [96, 72]);
    assert.match(await page.textContent("#job-rows tr td:nth-child(4)"), /^64\/64$/);
    // The chart has been drawn (non-background pixels on the canvas).
    const inked = await page.evaluate(() => {
      const c = document.getElementById("chart");
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 3; i < d.length; i += 4) if (d[i] > 0) ++n;
      return n;
    });
    assert.ok(inked > 100, "the error chart is empty");
    const shotDir = join(tmpRoot, "browser");
    mkdirSync(shotDir, { recursive: true });
    await page.screenshot({ path: join(shotDir, "page.png"), fullPage: true });
    console.log(`screenshot: ${join(shotDir, "page.png")}`);
    assert.deepEqual(consoleErrors, []);
  });
});

// Found by driving the page by hand: with an event stream per unfinished job,
// six of them took all of Chromium's connections to the server and every
// other request of the page waited (previews, cancel, the job list); rows
// rebuilt on every event dropped clicks and the keyboard focus; a thin image
// was stretched to 320 px wide. Seven jobs at once must leave it responsive.
test("seven unfinished jobs leave the page responsive, rows stay put, thin images stay thin", async () => {
  await onPage(async (page, url) => {
    // Count the page's open event streams.
    await page.addInitScript(() => {
      const Native = window.EventSource;
      window.__streams = [];
      window.EventSource = function (...args) { const es = new Native(...args); window.__streams.push(es); return es; };
      window.EventSource.prototype = Native.prototype;
    });
    const pageErrors = [];
    page.on("pageerror", (e) => pageErrors.push(e.message));
    // Listening before the page loads: Playwright intercepts file choosers
    // only once asked to, and a chooser opened before that is lost.
    const chooserOpened = new Promise((resolve) => page.once("filechooser", resolve));
    await page.goto(url + "/");
    // From the keyboard: the "choose files" button opens the file chooser.
    await page.focus("#choose-files");
    await page.keyboard.press("Enter");
    const chooser = await Promise.race([chooserOpened, new Promise((_, reject) =>
      setTimeout(() => reject(new Error("Enter on 'choose files' opened no file chooser")), 5000))]);
    await chooser.setFiles([join(scenes, "cornell.glb")]);
    await page.waitForFunction(() => document.getElementById("scene-id").textContent !== "none", null, { timeout: 30000 });

    await page.fill("input[name=width]", "32");
    await page.fill("input[name=height]", "24");
    await page.fill("input[name=spp]", "65536");  // the most a job may have: unfinished while the test runs
    for (let i = 1; i <= 7; ++i) {
      await page.click("#submit-job");
      await page.waitForFunction((n) => document.querySelectorAll("#job-rows tr").length === n, i, { timeout: 10000 })
        .catch(async () => { throw new Error(`job ${i} has no row; the page says: ${await page.textContent("#job-status")}`); });
    }
    const open = await page.evaluate(() => window.__streams.filter((es) => es.readyState !== 2).length);
    assert.ok(open <= 1, `the page holds ${open} event streams open for one job in the viewer`);
    // The viewer's job (the newest) shows its preview.
    await page.waitForFunction(() => {
      const img = document.querySelector(".previews img");
      return img && img.complete && img.naturalWidth === 32;
    }, null, { timeout: 15000 });

    // A row is the same element after progress events (the running job's
    // spp and time change meanwhile), and takes the keyboard.
    const oldest = await page.evaluate(() => { const rows = document.querySelectorAll("#job-rows tr"); return rows[rows.length - 1].dataset.job; });
    const running = await page.evaluate(async () => (await (await fetch("/api/v1/jobs")).json()).jobs.find((j) => j.state === "running").id);
    await page.evaluate((id) => { window.__row = document.querySelector(`#job-rows tr[data-job="${id}"]`); window.__time = window.__row.children[4].textContent; }, running);
    await page.waitForFunction(() => window.__row.children[4].textContent !== window.__time, null, { timeout: 15000 });
    assert.ok(await page.evaluate((id) => window.__row.isConnected && document.querySelector(`#job-rows tr[data-job="${id}"]`) === window.__row, running),
              "the row was rebuilt");
    await page.focus(`#job-rows tr[data-job="${oldest}"]`);
    await page.keyboard.press("Enter");
    await page.waitForFunction((id) => document.getElementById("viewer-job").textContent === id, oldest, { timeout: 5000 });
    // And says so to a screen reader: that row alone is the current one.
    await page.waitForFunction((id) => {
      const current = Array.from(document.querySelectorAll("#job-rows tr[aria-current=true]")).map((tr) => tr.dataset.job);
      return current.length === 1 && current[0] === id;
    }, oldest, { timeout: 5000 });

    // Cancel answers at once, for every job, from the rows.
    for (let i = 0; i < 7; ++i) {
      const button = await page.$("#job-rows tr button");
      if (!button) break;
      await button.click();
      await page.waitForFunction((n) => document.querySelectorAll("#job-rows tr button").length < n, 7 - i, { timeout: 5000 });
    }
    const states = await page.evaluate(async () => (await (await fetch("/api/v1/jobs")).json()).jobs.map((j) => j.state));
    assert.deepEqual(states, Array(7).fill("canceled"));

    // A 3x200 render is shown 320 px tall and about 5 px wide, not 320 wide.
    await page.fill("input[name=width]", "3");
    await page.fill("input[name=height]", "200");
    await page.fill("input[name=spp]", "4");
    await page.click("#submit-job");
    await page.waitForFunction(() => {
      const img = document.querySelector(".previews img");
      return img && img.complete && img.naturalWidth === 3 && img.naturalHeight === 200;
    }, null, { timeout: 30000 });
    const box = await (await page.$(".previews img")).boundingBox();
    assert.ok(box.width < 10 && Math.abs(box.height - 320) < 2, `3x200 image shown ${box.width}x${box.height}`);
    assert.deepEqual(pageErrors, []);
  });
});

// Found in review: with the viewer's stream refused (the server's stream
// limit, a proxy that buffers), the job list's progress asked for the image
// again under the URL it already had, and the page showed the first pass for
// good. Streams refused here by the page's own network layer.
test("with its event stream refused, the viewer's image still follows the job to its end", async () => {
  await onPage(async (page, url) => {
    let refused = 0;
    await page.route("**/events*", (route) => { ++refused; route.fulfill({ status: 503, headers: { "Retry-After": "60" }, body: "busy" }); });
    await page.goto(url + "/");
    await page.setInputFiles("#files", [join(scenes, "cornell.glb")]);
    await page.waitForFunction(() => document.getElementById("scene-id").textContent !== "none", null, { timeout: 30000 });
    await page.fill("input[name=width]", "64");
    await page.fill("input[name=height]", "48");
    await page.fill("input[name=spp]", "1024");
    await page.click("#submit-job");
    await page.waitForFunction(() => {
      const row = document.querySelector("#job-rows tr");
      return row && /^done/.test(row.children[1].textContent);
    }, null, { timeout: 120000 });
    assert.ok(refused >= 1, "no event stream was asked for, so none was refused");
    // The image shown ends up the finished one, pixel for pixel. (Asked for
    // again under an unchanged URL, Chromium shows its cached first pass and
    // still fires "load", so loads alone prove nothing.)
    const job = await page.evaluate(() => document.querySelector("#job-rows tr").dataset.job);
    const showsFinal = () => page.evaluate(async (id) => {
      const img = document.querySelector(".previews img");
      if (!img || !img.complete || img.naturalWidth !== 64) return false;
      const pixels = (source) => {
        const c = document.createElement("canvas");
        c.width = 64; c.height = 48;
        const g = c.getContext("2d");
        g.drawImage(source, 0, 0);
        return g.getImageData(0, 0, 64, 48).data;
      };
      const ev = document.getElementById("exposure").value;
      const answer = await fetch(`/api/v1/jobs/${id}/image.png?exposure=${ev}`, { cache: "no-store" });
      const final = pixels(await createImageBitmap(await answer.blob())), shown = pixels(img);
      return shown.every((v, i) => v === final[i]);
    }, job);
    let same = false;
    for (let i = 0; i < 50 && !(same = await showsFinal()); ++i) await new Promise((r) => setTimeout(r, 300));
    assert.ok(same, "the page still shows an image from before the job's end");
  });
});

// Found in review: while the job list failed, every poll (1.5 s) wrote its
// error over the status line, hiding a submit's answer, and the first poll
// that worked again blanked that answer.
test("a failing job list says so once and leaves a submit's answer standing", async () => {
  await onPage(async (page, url) => {
    await page.goto(url + "/");
    await page.setInputFiles("#files", [join(scenes, "cornell.glb")]);
    await page.waitForFunction(() => document.getElementById("scene-id").textContent !== "none", null, { timeout: 30000 });
    let listing = 0;
    const failList = (route) => {
      if (route.request().method() !== "GET") return route.continue();
      ++listing;
      return route.fulfill({ status: 500, contentType: "application/json",
                             body: JSON.stringify({ error: { code: "internal", message: "list broken" } }) });
    };
    await page.route(/\/api\/v1\/jobs$/, failList);
    await page.waitForFunction(() => /cannot list jobs/.test(document.getElementById("job-status").textContent), null, { timeout: 10000 });
    await page.fill("input[name=width]", "16");
    await page.fill("input[name=height]", "16");
    await page.fill("input[name=spp]", "4");
    await page.click("#submit-job");
    await page.waitForFunction(() => /^submitted /.test(document.getElementById("job-status").textContent), null, { timeout: 10000 });
    const polls = listing;
    while (listing < polls + 2) await new Promise((r) => setTimeout(r, 200));  // two more failed polls
    assert.match(await page.textContent("#job-status"), /^submitted /, "a failed poll wrote over the submit's answer");
    await page.unroute(/\/api\/v1\/jobs$/, failList);
    await page.waitForResponse((r) => /\/api\/v1\/jobs$/.test(r.url()) && r.request().method() === "GET" && r.status() === 200,
                               { timeout: 10000 });
    await page.waitForFunction(() => document.querySelectorAll("#job-rows tr").length === 1, null, { timeout: 10000 });
    await new Promise((r) => setTimeout(r, 200));  // the answer handled
    assert.match(await page.textContent("#job-status"), /^submitted /, "the first poll that worked blanked the submit's answer");
  });
});

// The layout at a laptop's 1280x800 and a phone's 390x844: every column of
// the job table visible without scrolling sideways (cards on the phone), the
// newest running job opened by itself (and /?job=ID opening another), the
// viewer's figures as numbers, the chart's axes titled and labelled, and the
// workers panel. Screenshots of both: BUILD/test-tmp/browser/layout-*.png.
async function api(url, method, path, body, type) {
  const r = await fetch(url + "/api/v1" + path, { method, body, headers: type ? { "Content-Type": type } : {} });
  if (!r.ok) throw new Error(`${method} ${path}: ${r.status} ${await r.text()}`);
  return r.json();
}

for (const viewport of [{ width: 1280, height: 800 }, { width: 390, height: 844 }]) {
  test(`layout at ${viewport.width}x${viewport.height}: columns, the running job, figures, axes, workers`, async () => {
    await onPage(async (page, url) => {
      const pageErrors = [];
      page.on("pageerror", (e) => pageErrors.push(e.message));
      const scene = (await api(url, "POST", "/scenes", readFileSync(join(scenes, "cornell.glb")), "model/gltf-binary")).id;
      const done = (await api(url, "POST", "/jobs", JSON.stringify({ scene, width: 24, height: 16, spp: 4 }), "application/json")).id;
      for (let i = 0; i < 100 && (await api(url, "GET", "/jobs/" + done)).state !== "done"; ++i) await new Promise((r) => setTimeout(r, 100));
      // The running job: long enough to stay running while the page looks at it.
      const running = (await api(url, "POST", "/jobs", JSON.stringify({ scene, width: 64, height: 48, spp: 65536 }), "application/json")).id;
      const later = (await api(url, "POST", "/jobs", JSON.stringify({ scene, width: 8, height: 8, spp: 1, priority: -1 }), "application/json")).id;

      await page.goto(url + "/");
      // Opening the page shows the newest running job, with no click.
      await page.waitForFunction((id) => document.getElementById("viewer-job").textContent === id, running, { timeout: 10000 });
      await page.waitForFunction(() => { const i = document.querySelector(".previews img"); return i && i.complete && i.naturalWidth === 64; },
                                 null, { timeout: 20000 });
      // Numbers: spp "N / 65536", elapsed in s, samples/s, an error estimate.
      await page.waitForFunction(() => /e-\d+$/.test(document.getElementById("stat-error").textContent), null, { timeout: 20000 });
      const stats = await page.evaluate(() => Object.fromEntries(["spp", "elapsed", "rate", "error"].map(
        (k) => [k, document.getElementById("stat-" + k).textContent])));
      assert.match(stats.spp, /^\d+ \/ 65536$/, JSON.stringify(stats));
      assert.match(stats.elapsed, /^\d+\.\d\d s$/, JSON.stringify(stats));
      assert.match(stats.rate, /^\d+(\.\d+)? [kMG]?$|^\d+$/, JSON.stringify(stats));
      assert.ok(Number(stats.error) > 0 && Number(stats.error) < 10, JSON.stringify(stats));
      // The chart: axis titles and labels in seconds and relative error, more than one on each axis.
      await page.waitForFunction(() => JSON.parse(document.getElementById("chart").dataset.labels || "[]").length > 8, null, { timeout: 20000 });
      const labels = await page.evaluate(() => JSON.parse(document.getElementById("chart").dataset.labels));
      for (const title of ["elapsed time (s)", "relative error (est.)", "samples per pixel"]) assert.ok(labels.includes(title), labels.join(" | "));
      assert.ok(labels.filter((l) => /^1e-?\d+$/.test(l)).length >= 2, "error axis labels: " + labels.join(" | "));
      assert.ok(labels.filter((l) => /^\d+(\.\d+)?$/.test(l)).length >= 4, "time axis labels: " + labels.join(" | "));
      // Workers: the local worker, alive.
      await page.waitForFunction(() => /local-0/.test(document.getElementById("worker-rows").textContent), null, { timeout: 10000 });
      assert.match(await page.textContent("#queue-info"), /queue: embedded — 1 of 1 alive/);
      assert.match(await page.textContent("#worker-rows tr td:nth-child(2)"), /^yes/);

      // Every column of the job table, visible inside the viewport: no sideways scrolling anywhere.
      await page.waitForFunction((n) => document.querySelectorAll("#job-rows tr").length === n, 3, { timeout: 10000 });
      const layout = await page.evaluate(() => {
        const row = document.querySelector("#job-rows tr");
        const cells = Array.from(row.children).slice(0, 5).map((td) => td.getBoundingClientRect());
        const button = row.querySelector("button").getBoundingClientRect();
        const table = document.querySelector("#jobs");
        return { cells: cells.map((r) => [r.left, r.right, r.width]), button: [button.left, button.right, button.width],
                 page: document.documentElement.scrollWidth, table: [table.scrollWidth, table.clientWidth],
                 header: getComputedStyle(document.querySelector("#jobs thead")).display };
      });
      const inside = ([l, r, w]) => w > 0 && l >= 0 && r <= viewport.width;
      assert.ok(layout.cells.every(inside) && inside(layout.button), JSON.stringify(layout));
      assert.ok(layout.page <= viewport.width, `the page scrolls sideways: ${JSON.stringify(layout)}`);
      assert.ok(layout.table[0] <= layout.table[1], `the job table scrolls sideways: ${JSON.stringify(layout)}`);
      if (viewport.width >= 1280) {
        assert.equal(layout.header, "table-header-group");
        // Beside the forms, not under them.
        const [side, work] = await page.evaluate(() => [".side", ".work"].map((q) => document.querySelector(q).getBoundingClientRect().left));
        assert.ok(work > side + 250, `the job table is not beside the forms (${side}, ${work})`);
      } else {
        // Stacked: each row a card whose cells say what they are.
        assert.equal(layout.header, "none");
        const label = await page.evaluate(() => getComputedStyle(document.querySelector("#job-rows tr td:nth-child(4)"), "::before").content);
        assert.match(label, /spp/);
        const boxes = await page.evaluate(() => ["#assets", "#submit", "#jobs", "#viewer", "#workers"].map((q) => {
          const r = document.querySelector(q).getBoundingClientRect();
          return [r.top, r.bottom, r.left];
        }));
        for (let i = 1; i < boxes.length; ++i)
          assert.ok(boxes[i][0] >= boxes[i - 1][1] && boxes[i][2] === boxes[0][2], `the panels are not stacked: ${JSON.stringify(boxes)}`);
      }
      const shotDir = join(tmpRoot, "browser");
      mkdirSync(shotDir, { recursive: true });
      const shot = join(shotDir, `layout-${viewport.width}x${viewport.height}.png`);
      await page.screenshot({ path: shot, fullPage: true });
      console.log(`screenshot: ${shot}`);

      // /?job=ID opens that job instead (an ended one here).
      await page.goto(url + "/?job=" + done);
      await page.waitForFunction((id) => document.getElementById("viewer-job").textContent === id, done, { timeout: 10000 });
      await page.waitForFunction(() => document.getElementById("stat-spp").textContent === "4 / 4", null, { timeout: 10000 });
      assert.notEqual(later, done);
      assert.deepEqual(pageErrors, []);
      await fetch(url + "/api/v1/jobs/" + running, { method: "DELETE" });
    }, viewport);
  });
}

// Issue 16: the page under its own strict Content-Security-Policy, on a server
// with a token: the token is exchanged for an HttpOnly session cookie, and
// uploads, the job, its event stream and its preview work with no token in a
// URL, in script-readable cookies or in storage.
test("the page works under its Content-Security-Policy, with its token in a session cookie", async () => {
  const tokenFile = join(mkdtempSync(join(tmpRoot, "browser-token-")), "tokens");
  const token = "browser-token-0123456789abcdef";
  writeFileSync(tokenFile, `${token} submit\n`);
  await onPage(async (page, url) => {
    const consoleErrors = [];
    page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
    const requested = [];
    page.on("request", (r) => requested.push(r.url()));
    await page.goto(url + "/");
    await page.fill("#token", token);
    await page.press("#token", "Tab");  // change: the page opens its session
    const until = async (what, ok, ms = 60000) => {
      const end = Date.now() + ms;
      for (;;) {
        const value = await what();
        if (ok(value)) return value;
        if (Date.now() > end) throw new Error(`still ${JSON.stringify(value)}`);
        await new Promise((r) => setTimeout(r, 100));
      }
    };
    await until(() => page.getAttribute("#token", "placeholder"), (p) => /signed in: submit/.test(p), 10000);
    assert.equal(await page.inputValue("#token"), "");
    // Before the token, the job list was refused (401); from here on nothing may fail.
    const violations = consoleErrors.filter((m) => /Content Security Policy|Refused to/.test(m));
    assert.deepEqual(violations, []);
    consoleErrors.length = 0;
    await page.setInputFiles("#files", [join(scenes, "cornell.glb")]);
    await until(() => page.textContent("#scene-id"), (t) => t !== "none", 30000);
    await page.fill("input[name=width]", "32");
    await page.fill("input[name=height]", "24");
    await page.fill("input[name=spp]", "16");
    await page.click("#submit-job");
    await until(() => page.textContent("#job-rows tr td:nth-child(2)").catch(() => ""), (t) => /^done/.test(t), 120000);
    await until(() => page.evaluate(() => {
      const img = document.querySelector(".previews img");
      return img ? [img.complete, img.naturalWidth] : [false, 0];
    }), ([complete, width]) => complete && width === 32, 30000);
    assert.equal(await page.evaluate(() => document.cookie), "", "the session cookie must be HttpOnly");
    assert.equal(await page.evaluate(() => JSON.stringify(localStorage)), "{}");
    assert.ok(requested.some((u) => u.includes("/events")), "the page opened no event stream");
    assert.deepEqual(requested.filter((u) => u.includes(token) || /[?&]token=/.test(u)), []);
    assert.deepEqual(consoleErrors, []);
  }, undefined, { serverArgs: ["--token-file", tokenFile], bypassCSP: false });
});

// Issue 15: a job that stops at a target error, from the form. The chart draws
// the target as a level across the plot, the viewer says how long is left,
// the mean spp and the tiles still rendering, then why the job stopped; the
// "samples" toggle shows the heat map of samples per pixel; a target out of
// range shows the server's message; a time limit ends a job "time limit".
test("a target-error job from the form: its target on the chart, ETA, stop reason, samples heat map", async () => {
  await onPage(async (page, url) => {
    const pageErrors = [];
    page.on("pageerror", (e) => pageErrors.push(e.message));
    await page.goto(url + "/");
    await page.setInputFiles("#files", [join(scenes, "cornell.glb")]);
    await page.waitForFunction(() => document.getElementById("scene-id").textContent !== "none", null, { timeout: 30000 });
    // Everything the viewer's figures say, as it changes.
    await page.evaluate(() => {
      window.__said = { eta: new Set(), active: new Set(), mean: new Set() };
      new MutationObserver(() => {
        for (const k of ["eta", "active", "mean"]) window.__said[k].add(document.getElementById("stat-" + k).textContent);
      }).observe(document.getElementById("stats"), { subtree: true, childList: true, characterData: true });
    });

    // Out of range: the server's 422 message, shown as an error, and no job.
    await page.fill("input[name=width]", "48");
    await page.fill("input[name=height]", "32");
    await page.fill("input[name=spp]", "256");
    await page.fill("input[name=tile]", "16");
    await page.fill("input[name=target_error]", "5");
    assert.match(await page.textContent("#spp-label"), /cap/, "with a target, spp is not labelled the cap");
    await page.click("#submit-job");
    await page.waitForFunction(() => /^rejected: /.test(document.getElementById("job-status").textContent), null, { timeout: 10000 })
      .catch(async () => { throw new Error(`a target of 5 was not refused; the page says: ${await page.textContent("#job-status")}`); });
    assert.match(await page.textContent("#job-status"), /'target_error' must be a relative MSE in \[1e-9, 1\]/);
    assert.ok(await page.evaluate(() => document.getElementById("job-status").classList.contains("error")));
    assert.equal(await page.evaluate(() => document.querySelectorAll("#job-rows tr").length), 0);

    // The target-error job: Cornell box 48x32, at most 256 spp, tiles of 16, target 3e-3.
    await page.fill("input[name=target_error]", "3e-3");
    await page.click("#submit-job");
    await page.waitForFunction(() => /^submitted /.test(document.getElementById("job-status").textContent), null, { timeout: 10000 });
    const job = await page.evaluate(() => document.getElementById("job-status").textContent.replace(/^submitted /, ""));
    const sent = await (await fetch(`${url}/api/v1/jobs/${job}`)).json();
    assert.equal(sent.target_error, 3e-3, "the form did not send target_error: " + JSON.stringify(sent));
    await page.waitForFunction(() => {
      const row = document.querySelector("#job-rows tr");
      return row && /^done/.test(row.children[1].textContent);
    }, null, { timeout: 120000 });
    const status = await (await fetch(`${url}/api/v1/jobs/${job}`)).json();
    assert.equal(status.stop_reason, "target_error", JSON.stringify(status));

    // Why it stopped, in words, in the figures and the caption.
    await page.waitForFunction(() => document.getElementById("stat-stop").textContent === "reached the target error", null, { timeout: 10000 })
      .catch(async () => { throw new Error(`the stop reason reads "${await page.textContent("#stat-stop")}"`); });
    assert.match(await page.textContent(`#caption-${job}`), /reached the target error/);
    assert.ok(await page.isVisible("#stat-stop") && !(await page.isVisible("#stat-eta")), "the ended job's figures still show a time left");
    // While it ran: a time left, the tiles still rendering out of the 6, a mean spp.
    const said = await page.evaluate(() => Object.fromEntries(Object.entries(window.__said).map(([k, v]) => [k, Array.from(v)])));
    assert.ok(said.eta.some((t) => /^(about \d+ (s|min) left|less than 1 s left)$/.test(t)), "no time left shown: " + JSON.stringify(said));
    assert.ok(said.active.some((t) => /^[1-6] of 6$/.test(t)), "no tiles rendering shown: " + JSON.stringify(said));
    // The mean spp the job reports, as the page rounds it (a tenth below 100).
    const mean = status.samples_mean;
    assert.ok(mean >= 16 && mean < 256, JSON.stringify(status));
    assert.equal(await page.textContent("#stat-mean"), mean >= 100 ? mean.toFixed(0) : mean.toFixed(1));

    // The chart: the target labelled, and drawn as a level across the plot on its row
    // (near-white pixels on most of that row; the curves cross it at a few points).
    await page.waitForFunction(() => JSON.parse(document.getElementById("chart").dataset.targets || "[]").length === 1, null, { timeout: 10000 });
    const chart = await page.evaluate(() => {
      const c = document.getElementById("chart");
      const [{ target, row }] = JSON.parse(c.dataset.targets);
      const d = c.getContext("2d").getImageData(64, row, c.width - 64 - 52, 1).data;
      const white = (y) => {
        const e = c.getContext("2d").getImageData(64, y, c.width - 64 - 52, 1).data;
        let n = 0;
        for (let i = 0; i < e.length; i += 4) if (e[i] > 200 && e[i + 1] > 200 && e[i + 2] > 200 && e[i + 3] > 200) ++n;
        return n;
      };
      return { target, row, width: d.length / 4, onRow: white(row), rowsAway: [white(row - 3), white(row + 3)],
               labels: JSON.parse(c.dataset.labels) };
    });
    assert.equal(chart.target, 3e-3);
    assert.ok(chart.labels.includes("target 3e-3"), "the target is not labelled: " + chart.labels.join(" | "));
    assert.ok(chart.onRow > 0.5 * chart.width, `the target row has ${chart.onRow} of ${chart.width} pixels of the line`);
    assert.ok(chart.rowsAway.every((n) => n < 0.2 * chart.width), "a near-white band, not a line: " + JSON.stringify(chart));
    // Its row is where 3e-3 sits on the chart's log axis, between the decade labels' rows.
    const decades = await page.evaluate(() => JSON.parse(document.getElementById("chart").dataset.labels).filter((l) => /^1e-?\d+$/.test(l)));
    assert.ok(decades.includes("1e-3") && decades.includes("1e-2"), "the error axis does not span the target: " + decades.join(" "));

    // The samples heat map instead of the image: its URL, loaded, the job's size and
    // the server's samples.png pixel for pixel; unticked, the image again.
    assert.match(await page.getAttribute(".previews img", "src"), /\/image\.png\?/);
    await page.check("#show-samples");
    await page.waitForFunction((id) => {
      const img = document.querySelector(".previews img");
      return img && img.getAttribute("src").startsWith(`/api/v1/jobs/${id}/samples.png`) && img.complete && img.naturalWidth === 48;
    }, job, { timeout: 10000 }).catch(async () => { throw new Error(`the image shows ${await page.getAttribute(".previews img", "src")}`); });
    const sameAsServer = await page.evaluate(async (id) => {
      const pixels = (source) => {
        const c = document.createElement("canvas");
        c.width = 48; c.height = 32;
        const g = c.getContext("2d");
        g.drawImage(source, 0, 0);
        return g.getImageData(0, 0, 48, 32).data;
      };
      const heat = pixels(await createImageBitmap(await (await fetch(`/api/v1/jobs/${id}/samples.png`, { cache: "no-store" })).blob()));
      const shown = pixels(document.querySelector(".previews img"));
      return [shown.every((v, i) => v === heat[i]), document.querySelector(".previews img").naturalHeight];
    }, job);
    assert.deepEqual(sameAsServer, [true, 32], "the image shown is not the job's samples.png");
    assert.match(await page.textContent(`#caption-${job}`), /samples per pixel/);
    await page.uncheck("#show-samples");
    await page.waitForFunction(() => /\/image\.png\?/.test(document.querySelector(".previews img").getAttribute("src")), null, { timeout: 5000 });

    // A time limit: sent as time_limit_s, the job ends "time limit" with its time left shown meanwhile.
    await page.fill("input[name=target_error]", "");
    assert.doesNotMatch(await page.textContent("#spp-label"), /cap/);
    await page.fill("input[name=spp]", "65536");
    await page.fill("input[name=time_limit_s]", "2");
    await page.evaluate(() => { window.__said.eta.clear(); });
    await page.click("#submit-job");
    await page.waitForFunction((n) => document.querySelectorAll("#job-rows tr").length === n, 2, { timeout: 10000 });
    const limited = await page.evaluate(() => document.querySelector("#job-rows tr").dataset.job);
    const asked = await (await fetch(`${url}/api/v1/jobs/${limited}`)).json();
    if (asked.time_limit_s !== 2) await fetch(`${url}/api/v1/jobs/${limited}`, { method: "DELETE" });
    assert.equal(asked.time_limit_s, 2, "the form did not send time_limit_s: " + JSON.stringify(asked));
    assert.equal(asked.target_error, undefined, "an emptied target was still sent");
    await page.waitForFunction(() => document.getElementById("stat-stop").textContent === "time limit", null, { timeout: 60000 })
      .catch(async () => { throw new Error(`the stop reason reads "${await page.textContent("#stat-stop")}"`); });
    assert.equal((await (await fetch(`${url}/api/v1/jobs/${limited}`)).json()).stop_reason, "time_limit");
    const etas = await page.evaluate(() => Array.from(window.__said.eta));
    assert.ok(etas.some((t) => /^(about [12] s left|less than 1 s left)$/.test(t)), "no time left within the 2 s limit: " + etas.join(" | "));
    assert.equal(await page.evaluate(() => JSON.parse(document.getElementById("chart").dataset.targets).length), 0,
                 "a job without a target has a target line");

    const shotDir = join(tmpRoot, "browser");
    mkdirSync(shotDir, { recursive: true });
    // Back to the target-error job, its heat map shown, for the screenshot.
    await page.click(`#job-rows tr[data-job="${job}"]`);
    await page.check("#show-samples");
    await page.waitForFunction(() => { const i = document.querySelector(".previews img"); return i && i.complete && i.naturalWidth === 48; }, null, { timeout: 10000 });
    await page.waitForFunction(() => JSON.parse(document.getElementById("chart").dataset.targets || "[]").length === 1, null, { timeout: 10000 });
    const shot = join(shotDir, "page-target.png");
    await page.screenshot({ path: shot, fullPage: true });
    console.log(`screenshot: ${shot}`);
    assert.deepEqual(pageErrors, []);
  });
});
