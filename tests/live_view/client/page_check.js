// Opens the bridge's built-in page in headless Chromium (Debian's
// /usr/bin/chromium driven by playwright-core) while a replay runs, and
// checks that the trajectory and camera panels update:
//   node page_check.js http://127.0.0.1:PORT/ SCREENSHOT.png OUT.json --cameras N [--ground-truth]
//                      [--chromium PATH] [--timeout S]
// Passes when, between two samples of the page's counters (window.omnislamLive),
// the trajectory grew, every camera panel drew a new thumbnail and overlay,
// and the top view has trajectory-coloured pixels (and, with --ground-truth,
// the ground truth arrived, has pixels of its colour and the pose error is
// shown); saves a screenshot.
"use strict";

const fs = require("fs");
const { chromium } = require("playwright-core");

const [url, shotPath, outPath, ...rest] = process.argv.slice(2);
if (!url || !shotPath || !outPath) {
  console.error("usage: node page_check.js URL SCREENSHOT.png OUT.json --cameras N [--chromium PATH] [--timeout S]");
  process.exit(2);
}
const opt = (name, dflt) => {
  const i = rest.indexOf(name);
  return i >= 0 ? rest[i + 1] : dflt;
};
const cameras = Number(opt("--cameras", 1));
const executablePath = opt("--chromium", "/usr/bin/chromium");
const timeoutS = Number(opt("--timeout", 120));
const expectGroundTruth = rest.includes("--ground-truth");

(async () => {
  if (!fs.existsSync(executablePath)) {
    console.error(`page_check: no Chromium at ${executablePath} (Debian package chromium, tools/setup-deps)`);
    process.exit(2);
  }
  const browser = await chromium.launch({ executablePath, headless: true, args: ["--no-sandbox", "--disable-gpu"] });
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  const consoleErrors = [];
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  await page.goto(url);
  await page.waitForFunction(() => window.omnislamLive && window.omnislamLive.connected, null, { timeout: 30000 });
  console.log("page_check: page open and connected");
  const sample = () => page.evaluate(() => JSON.parse(JSON.stringify(window.omnislamLive)));
  const end = Date.now() + timeoutS * 1000;
  const samples = [];
  let first = null, second = null;
  const ready = (s) => s.trajectoryPoses >= 1 && (!expectGroundTruth || s.groundTruthPoses > 1) && [...Array(cameras).keys()].every((i) => s.cameraImages[i] > 0 && s.cameraOverlays[i] > 0);
  while (Date.now() < end) {
    const s = await sample();
    samples.push({ t: Date.now(), ...s });
    if (!first && ready(s)) first = s;
    else if (first && s.trajectoryPoses > first.trajectoryPoses && (!expectGroundTruth || s.poseErrorM !== null) &&
             [...Array(cameras).keys()].every((i) => s.cameraImages[i] > first.cameraImages[i] &&
                                                     s.cameraOverlays[i] > first.cameraOverlays[i])) {
      second = s;
      break;
    }
    await new Promise((r) => setTimeout(r, 100));
  }
  // Trajectory (#4ea1ff) and ground-truth (#e040fb) pixels on the top view.
  const pixelsOf = (rgb) => page.evaluate((rgb) => {
    const c = document.getElementById("top");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - rgb[0]) < 24 && Math.abs(d[i + 1] - rgb[1]) < 24 && Math.abs(d[i + 2] - rgb[2]) < 24) n++;
    return n;
  }, rgb);
  const trajectoryPixels = await pixelsOf([0x4e, 0xa1, 0xff]);
  const groundTruthPixels = await pixelsOf([0xe0, 0x40, 0xfb]);
  const poseError = await page.evaluate(() => document.getElementById("pose-error").textContent);
  const cameraLabels = await page.$$eval(".cam div", (els) => els.map((e) => e.textContent));
  const healthRows = await page.$$eval("#health tr", (els) => els.length);
  await page.screenshot({ path: shotPath, fullPage: true });
  await browser.close();
  const out = { first, second, trajectoryPixels, groundTruthPixels, poseError, cameraLabels, healthRows, consoleErrors,
                samples: samples.length,
                passed: !!(first && second && trajectoryPixels > 0 && (!expectGroundTruth || groundTruthPixels > 0) &&
                           consoleErrors.length === 0) };
  fs.writeFileSync(outPath, JSON.stringify(out, null, 1));
  console.log(`page_check: ${out.passed ? "passed" : "FAILED"}; first ${JSON.stringify(first)}; second ${JSON.stringify(second)}; ` +
              `${trajectoryPixels} trajectory pixels, ${groundTruthPixels} ground-truth pixels, pose error ${poseError} m; console errors: ${consoleErrors.join(" | ")}`);
  process.exit(out.passed ? 0 : 1);
})().catch((e) => {
  console.error(`page_check: ${e.stack || e}`);
  process.exit(2);
});
