// Validates glTF files with the Khronos glTF-Validator (npm `gltf-validator`): prints every
// message and exits non-zero when a file has an error or a warning (infos and hints are
// printed, not counted).
//
//     node tests/viewer/validate.mjs FILE.glb [FILE.gltf ...]
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

let bad = 0;
for (const file of process.argv.slice(2)) {
  const bytes = new Uint8Array(await readFile(file));
  const dir = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 1000,
    externalResourceFunction: async (uri) => new Uint8Array(await readFile(path.join(dir, decodeURIComponent(uri)))),
  });
  const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
  for (const m of messages) {
    const level = ["error", "warning", "info", "hint"][m.severity] ?? m.severity;
    console.log(`${file}: ${level} ${m.code} ${m.pointer ?? ""}: ${m.message}`);
  }
  const info = report.info ?? {};
  console.log(
    `${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints` +
      ` (${info.totalVertexCount ?? "?"} vertices, ${info.animationCount ?? 0} animations, ${info.maxInfluences ?? "?"} influences)`,
  );
  if (numErrors > 0 || numWarnings > 0) bad += 1;
}
process.exit(bad > 0 ? 1 : 0);
