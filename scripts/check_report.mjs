// Opens a gaitcap report.html in headless Chromium (playwright-core, Debian's /usr/bin/chromium) with every
// non-file request blocked, and checks that the page is self-contained and renders:
//   - no request other than the page itself (file://) is attempted (any attempt fails the check),
//   - every <img> has decoded (naturalWidth > 0) and every <svg> is laid out with a non-zero size,
//   - a full-page screenshot is written to --screenshot (its pixels are checked by the Python runner).
// Usage: node scripts/check_report.mjs REPORT.html --screenshot OUT.png [--min-images N] [--min-svgs N]
// Exit status 0 on success, 1 on failure (with a message naming what failed).
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const CHROMIUM = process.env.GAITCAP_CHROMIUM || '/usr/bin/chromium';

function parseArgs(argv) {
  const out = { report: null, screenshot: null, minImages: 1, minSvgs: 1 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--screenshot') out.screenshot = argv[++i];
    else if (a === '--min-images') out.minImages = Number(argv[++i]);
    else if (a === '--min-svgs') out.minSvgs = Number(argv[++i]);
    else if (!out.report) out.report = a;
    else throw new Error(`unexpected argument ${a}`);
  }
  if (!out.report || !out.screenshot) throw new Error('usage: check_report.mjs REPORT.html --screenshot OUT.png');
  return out;
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  const url = pathToFileURL(path.resolve(args.report)).href;
  const browser = await chromium.launch({
    executablePath: CHROMIUM,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
  const failures = [];
  const blocked = [];
  try {
    const context = await browser.newContext({ viewport: { width: 1360, height: 900 }, offline: true });
    await context.route('**/*', (route) => {
      const u = route.request().url();
      if (u.startsWith('file://') || u.startsWith('data:')) return route.continue();
      blocked.push(u);
      return route.abort();
    });
    const page = await context.newPage();
    page.on('pageerror', (e) => failures.push(`page error: ${e.message}`));
    page.on('console', (m) => { if (m.type() === 'error') failures.push(`console error: ${m.text()}`); });
    await page.goto(url, { waitUntil: 'load' });
    const stats = await page.evaluate(async () => {
      const imgs = [...document.images];
      await Promise.all(imgs.map((im) => (im.complete ? null : new Promise((r) => { im.onload = im.onerror = r; }))));
      const svgs = [...document.querySelectorAll('svg')];
      return {
        images: imgs.map((im) => ({ alt: im.alt, w: im.naturalWidth, h: im.naturalHeight, data: im.src.startsWith('data:') })),
        svgs: svgs.map((s) => { const r = s.getBoundingClientRect(); return { w: r.width, h: r.height, kids: s.childElementCount }; }),
        title: document.title,
        height: document.documentElement.scrollHeight,
      };
    });
    if (stats.images.length < args.minImages) failures.push(`${stats.images.length} <img>, expected at least ${args.minImages}`);
    stats.images.forEach((im, i) => {
      if (!(im.w > 0 && im.h > 0)) failures.push(`<img> ${i} (${im.alt}) did not decode: naturalWidth ${im.w}`);
      if (!im.data) failures.push(`<img> ${i} (${im.alt}) is not a data URI`);
    });
    if (stats.svgs.length < args.minSvgs) failures.push(`${stats.svgs.length} <svg>, expected at least ${args.minSvgs}`);
    stats.svgs.forEach((s, i) => {
      if (!(s.w > 0 && s.h > 0 && s.kids > 0)) failures.push(`<svg> ${i} renders ${s.w}x${s.h} with ${s.kids} elements`);
    });
    await page.screenshot({ path: args.screenshot, fullPage: true });
    console.log(`${args.report}: "${stats.title}", ${stats.images.length} images, ${stats.svgs.length} SVG plots, ` +
      `page ${stats.height} px tall; screenshot ${args.screenshot}`);
  } finally {
    await browser.close();
  }
  for (const u of blocked) failures.push(`the page tried to load ${u} (network is not allowed)`);
  for (const f of failures) console.log(`FAIL ${f}`);
  console.log(`check_report: ${failures.length ? 'FAIL' : 'PASS'} ${args.report}`);
  process.exit(failures.length ? 1 : 0);
}

main().catch((e) => { console.error(`FAIL ${e.stack || e}`); process.exit(1); });
