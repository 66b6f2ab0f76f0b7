// Runs the Khronos glTF validator on one file and prints its issue summary
// as JSON. Usage: node validate_gltf.js <dir holding node_modules> <file.gltf>
"use strict";
const path = require("path");
const fs = require("fs");
const [prefix, file] = process.argv.slice(2);
const validator = require(path.join(prefix, "node_modules", "gltf-validator"));
const data = new Uint8Array(fs.readFileSync(file));
validator
  .validateBytes(data, { uri: path.basename(file), maxIssues: 200 })
  .then((report) => process.stdout.write(JSON.stringify(report.issues) + "\n"))
  .catch((e) => {
    process.stderr.write("validator failed: " + String(e) + "\n");
    process.exit(2);
  });
