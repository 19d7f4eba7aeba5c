// Runs the Khronos glTF Validator on .gltf / .glb files and prints one JSON report.
//
//   node validate_gltf.mjs FILE [FILE ...]
//
// stdout: {"validator": VERSION, "files": [{"file", "errors", "warnings", "infos",
//          "hints", "messages": [{"code", "severity", "pointer", "message"}]}]}
// Exit status: 0 when every file has no errors and no warnings, 1 otherwise,
// 3 when the validator package is not installed next to this script (install it
// with `npm --prefix tests/app/interchange ci`).
import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";
import path from "node:path";

const require = createRequire(import.meta.url);

let validator;
try {
  validator = require("gltf-validator");
} catch {
  process.stderr.write(
    "gltf-validator is not installed: run `npm --prefix tests/app/interchange ci`\n",
  );
  process.exit(3);
}

// Severity numbers used by the validator's report.
const SEVERITY = ["error", "warning", "info", "hint"];

async function validateFile(file) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0,
    writeTimestamp: false,
    // Separate .bin buffers and image files are resolved beside the asset.
    externalResourceFunction: (uri) =>
      readFile(path.resolve(path.dirname(file), decodeURIComponent(uri))).then(
        (data) => new Uint8Array(data),
      ),
  });
  const issues = report.issues;
  return {
    file,
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    hints: issues.numHints,
    messages: issues.messages.map((m) => ({
      code: m.code,
      severity: SEVERITY[m.severity] ?? String(m.severity),
      pointer: m.pointer ?? null,
      message: m.message,
    })),
  };
}

const files = process.argv.slice(2);
if (files.length === 0) {
  process.stderr.write("usage: node validate_gltf.mjs FILE [FILE ...]\n");
  process.exit(2);
}

const results = [];
for (const file of files) {
  try {
    results.push(await validateFile(file));
  } catch (err) {
    // The validator rejects the promise when it cannot even detect the format.
    results.push({ file, errors: 1, warnings: 0, infos: 0, hints: 0,
      messages: [{ code: "UNREADABLE", severity: "error", pointer: null,
        message: String(err) }] });
  }
}
process.stdout.write(JSON.stringify({ validator: validator.version(), files: results }) + "\n");
process.exit(results.every((r) => r.errors === 0 && r.warnings === 0) ? 0 : 1);
