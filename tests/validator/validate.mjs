// Validates glTF/GLB files with the Khronos glTF validator.
// Usage: node validate.mjs FILE...
// Prints one JSON line per file: {"file", "errors", "warnings", "messages": [first errors]}.
// Exit code 0 when every file has 0 errors, 1 otherwise, 2 on usage or I/O problems.
import { readFile } from "node:fs/promises";
import path from "node:path";
import validator from "gltf-validator";

const files = process.argv.slice(2);
if (files.length === 0) {
  console.error("usage: node validate.mjs FILE...");
  process.exit(2);
}

let failed = false;
for (const file of files) {
  const bytes = new Uint8Array(await readFile(file));
  const dir = path.dirname(file);
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 50,
    externalResourceFunction: (uri) =>
      readFile(path.join(dir, decodeURIComponent(uri))).then((b) => new Uint8Array(b)),
  });
  const errors = report.issues.messages.filter((m) => m.severity === 0);
  console.log(
    JSON.stringify({
      file,
      errors: report.issues.numErrors,
      warnings: report.issues.numWarnings,
      messages: errors.slice(0, 10).map((m) => `${m.code} ${m.pointer ?? ""}: ${m.message}`),
    }),
  );
  if (report.issues.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
