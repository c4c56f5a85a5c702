// Loads an avatar in headless Chromium with three.js (the page of index.html / viewer.mjs,
// served on 127.0.0.1) and checks what a viewer does with it: no console errors, a skinned
// mesh with the expected number of morph targets, a rendered frame that is not empty, and two
// frames of the animation that differ. Screenshots go to the output folder.
//
//     node tests/viewer/check.mjs AVATAR.glb --morph-targets N [--out DIR] [--chromium PATH]
import { chromium } from "playwright-core";
import { mkdtemp, mkdir } from "node:fs/promises";
import { tmpdir } from "node:os";
import path from "node:path";
import { serve } from "./serve.mjs";

const args = process.argv.slice(2);
const opt = (name, dflt) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : dflt; };
const avatar = args[0];
const wantTargets = Number(opt("--morph-targets", "-1"));
const out = opt("--out", "viewer-shots");
const exe = opt("--chromium", "/usr/bin/chromium");
let failed = 0;
const check = (name, ok, detail = "") => {
  console.log(`${ok ? "ok  " : "FAIL"} ${name}${detail ? ": " + detail : ""}`);
  if (!ok) failed += 1;
};

await mkdir(out, { recursive: true });
const server = await serve(avatar);
const port = server.address().port;
const profile = await mkdtemp(path.join(tmpdir(), "meshlam-chromium-"));
const context = await chromium.launchPersistentContext(profile, {
  executablePath: exe,
  headless: true,
  viewport: { width: 640, height: 640 },
  args: ["--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
});
const page = context.pages()[0] ?? (await context.newPage());
const errors = [];
page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
page.on("pageerror", (e) => errors.push(String(e)));
try {
  await page.goto(`http://127.0.0.1:${port}/index.html?file=avatar.glb&test=1`);
  await page.waitForFunction(() => window.__avatar?.ready, null, { timeout: 120000 });
  const a = await page.evaluate(() => ({ m: window.__avatar.morphTargets, s: window.__avatar.skinned,
    j: window.__avatar.joints, d: window.__avatar.duration }));
  check("the avatar loads as a skinned mesh", a.s, `${a.j} joints`);
  if (wantTargets >= 0) check("morph targets", a.m === wantTargets, `${a.m} (expected ${wantTargets})`);
  check("the file has an animation", a.d > 0, `${a.d.toFixed(2)} s`);
  const frame = async (t, name) => {
    await page.evaluate((t) => window.__avatar.render(t), t);
    const s = await page.evaluate(() => window.__avatar.stats());
    await page.screenshot({ path: path.join(out, name) });
    return s;
  };
  const s1 = await frame(Math.min(0.3, a.d), "frame-early.png");
  const s2 = await frame(Math.min(2.6, a.d), "frame-late.png");
  const share = s1.lit / (s1.coarse.length || 1);
  check("a rendered frame is not empty", share > 0.02, `${(100 * share).toFixed(1)} % of the samples drawn`);
  let diff = 0;
  for (let i = 0; i < s1.coarse.length; i++) if (Math.abs(s1.coarse[i] - s2.coarse[i]) > 12) diff += 1;
  check("two frames of the animation differ", diff > 20, `${diff} of ${s1.coarse.length} samples changed`);
  check("no console errors", errors.length === 0, errors.slice(0, 5).join(" | "));
  console.log(`screenshots: ${path.resolve(out)}`);
} catch (e) {
  check("the page ran", false, String(e));
} finally {
  await context.close();
  server.close();
}
console.log(`${failed === 0 ? "all checks passed" : failed + " check(s) failed"}`);
process.exit(failed === 0 ? 0 : 1);
