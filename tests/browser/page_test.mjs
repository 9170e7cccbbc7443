// The web page in a real browser: Debian's chromium driven by playwright-core
// loads the page of a real tessera-server, uploads the demo scene and probe,
// submits a job, sees at least two preview updates and the final image, and
// saves a screenshot under the build tree.
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtempSync, mkdirSync } from "node:fs";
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

async function startServer() {
  mkdirSync(tmpRoot, { recursive: true });
  const data = mkdtempSync(join(tmpRoot, "browser-data-"));
  const port = await freePort();
  const proc = spawn(join(bin, "tessera-server"), ["--listen", `127.0.0.1:${port}`, "--data", data, "--workers", "1"],
                     { stdio: ["ignore", "inherit", "inherit"] });
  const url = `http://127.0.0.1:${port}`;
  for (let i = 0; i < 100; ++i) {
    try { if ((await fetch(url + "/healthz")).ok) return { proc, url }; } catch (e) { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
  proc.kill("SIGKILL");
  throw new Error("tessera-server did not start");
}

test("the page uploads, renders, streams previews and shows the final image", async () => {
  const { proc, url } = await startServer();
  const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args: chromiumFlags, headless: true });
  try {
    const page = await browser.newPage({ viewport: { width: 1200, height: 1000 } });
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
  } finally {
    await browser.close();
    proc.kill("SIGTERM");
  }
});
