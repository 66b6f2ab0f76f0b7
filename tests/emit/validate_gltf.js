// SPDX-License-Identifier: MIT
// Runs the Khronos glTF validator on glTF files and prints, per file, one
// line with its issue summary as JSON.
// Usage: node validate_gltf.js <dir holding node_modules> <file.gltf>...
"use strict";
const path = require("path");
const fs = require("fs");
const [prefix, ...files] = process.argv.slice(2);
const validator = require(path.join(prefix, "node_modules", "gltf-validator"));
(async () => {
  for (const file of files) {
    const data = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(data, { uri: path.basename(file), maxIssues: 200 });
    process.stdout.write(JSON.stringify(report.issues) + "\n");
  }
})().catch((e) => {
  process.stderr.write("validator failed: " + String(e) + "\n");
  process.exit(2);
});
