// Renders an `aviary report` index.html in headless Chromium (the Debian package, no
// browser download) from disk, checks that every expected figure is present and has
// loaded, that the page logged no console error and fetched nothing from the network,
// and writes a full-page screenshot.
//
//   node tests/node/check_report.mjs INDEX_HTML SCREENSHOT_PNG FIGURE [FIGURE…]
//
// FIGURE: the expected figure names (`paths`, `distance`, …), in page order.
// Exit 0: all checks hold; 1: a check failed (printed); 2: bad usage or no browser.
// Environment: AVIARY_CHROMIUM (default /usr/bin/chromium).

import { existsSync, mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve } from "node:path";
import { pathToFileURL } from "node:url";

const [indexArg, shotArg, ...expected] = process.argv.slice(2);
if (!indexArg || !shotArg || expected.length === 0) {
  console.error("usage: check_report.mjs INDEX_HTML SCREENSHOT_PNG FIGURE [FIGURE…]");
  process.exit(2);
}
const executablePath = process.env.AVIARY_CHROMIUM ?? "/usr/bin/chromium";
if (!existsSync(executablePath)) {
  console.error(
    `check_report: no Chromium at ${executablePath}: install it with \`apt-get install -y chromium\` ` +
      "(or set AVIARY_CHROMIUM)",
  );
  process.exit(2);
}

let chromium;
try {
  ({ chromium } = await import("playwright-core"));
} catch (e) {
  console.error(
    `check_report: playwright-core is not installed (${e.message}): run \`npm ci --prefix tests/node\``,
  );
  process.exit(2);
}

const userDataDir = mkdtempSync(join(tmpdir(), "aviary-chromium-"));
const failures = [];
let context;
try {
  context = await chromium.launchPersistentContext(userDataDir, {
    executablePath,
    headless: true,
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
    viewport: { width: 1400, height: 1000 },
    timeout: 60_000,
  });
  const page = context.pages()[0] ?? (await context.newPage());
  const consoleErrors = [];
  page.on("console", (m) => {
    if (m.type() === "error") consoleErrors.push(m.text());
  });
  page.on("pageerror", (e) => consoleErrors.push(String(e)));
  const external = [];
  page.on("request", (r) => {
    if (!r.url().startsWith("file:")) external.push(r.url());
  });
  const failed = [];
  page.on("requestfailed", (r) => failed.push(`${r.url()}: ${r.failure()?.errorText}`));

  const url = pathToFileURL(resolve(indexArg)).href;
  await page.goto(url, { waitUntil: "load", timeout: 60_000 });
  const figures = await page.evaluate(() =>
    Array.from(document.querySelectorAll("figure img.figure")).map((img) => ({
      id: img.closest("figure")?.id ?? "",
      src: img.getAttribute("src"),
      complete: img.complete,
      naturalWidth: img.naturalWidth,
      naturalHeight: img.naturalHeight,
    })),
  );
  const ids = figures.map((f) => f.id.replace(/^fig-/, ""));
  if (JSON.stringify(ids) !== JSON.stringify(expected)) {
    failures.push(`figures on the page: [${ids}], expected [${expected}]`);
  }
  for (const f of figures) {
    if (!(f.complete && f.naturalWidth > 0 && f.naturalHeight > 0)) {
      failures.push(`figure ${f.id} (${f.src}) did not load: ${JSON.stringify(f)}`);
    }
  }
  const verdict = await page.evaluate(() => document.getElementById("verdict")?.textContent ?? null);
  if (verdict !== "PASS" && verdict !== "FAIL") {
    failures.push(`no summary verdict on the page (got ${verdict})`);
  }
  for (const e of consoleErrors) failures.push(`console error: ${e}`);
  for (const u of external) failures.push(`page fetched a non-file resource: ${u}`);
  for (const r of failed) failures.push(`request failed: ${r}`);

  await page.screenshot({ path: shotArg, fullPage: true });
  console.log(
    `check_report: ${figures.length} figure(s) loaded [${ids}], verdict ${verdict}, screenshot ${shotArg}`,
  );
} catch (e) {
  failures.push(`browser: ${e.stack ?? e}`);
} finally {
  if (context) await context.close().catch(() => {});
  rmSync(userDataDir, { recursive: true, force: true });
}
if (failures.length > 0) {
  for (const f of failures) console.error(`check_report: ${f}`);
  process.exit(1);
}
