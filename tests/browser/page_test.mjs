// The web page in a real browser: Debian's chromium driven by playwright-core
// loads the page of a real tessera-server, uploads the demo scene and probe,
// submits a job, sees at least two preview updates and the final image, and
// saves a screenshot under the build tree.
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtempSync, mkdirSync, writeFileSync } from "node:fs";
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
async function onPage(body, { serverArgs = [], bypassCSP = true } = {}) {
  const { proc, url } = await startServer(serverArgs);
  const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args: chromiumFlags, headless: true });
  try {
    await body(await browser.newPage({ viewport: { width: 1200, height: 1000 }, bypassCSP }), url);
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
  }, { serverArgs: ["--token-file", tokenFile], bypassCSP: false });
});
