// Serves the viewer page and one avatar file on 127.0.0.1, so a person can look at an export:
//
//     node tests/viewer/serve.mjs AVATAR.glb [PORT]
//
// then open the printed address. Only this folder (the page, three.js from node_modules) and
// the given file (as /avatar.glb) are served. `check.mjs` uses `serve()` too.
import { createServer } from "node:http";
import { readFile } from "node:fs/promises";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const types = { ".html": "text/html", ".mjs": "text/javascript", ".js": "text/javascript",
  ".glb": "model/gltf-binary", ".json": "application/json" };

export function serve(avatar, port = 0) {
  const server = createServer(async (req, res) => {
    const url = new URL(req.url, "http://localhost");
    let file;
    if (url.pathname === "/avatar.glb") file = path.resolve(avatar);
    else {
      const rel = url.pathname === "/" ? "index.html" : decodeURIComponent(url.pathname.slice(1));
      file = path.resolve(here, rel);
      if (!file.startsWith(here + path.sep)) { res.writeHead(403).end(); return; }
    }
    try {
      const body = await readFile(file);
      res.writeHead(200, { "content-type": types[path.extname(file)] ?? "application/octet-stream" });
      res.end(body);
    } catch {
      res.writeHead(404).end();
    }
  });
  return new Promise((resolve) => server.listen(port, "127.0.0.1", () => resolve(server)));
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const [avatar, port] = process.argv.slice(2);
  if (!avatar) {
    console.error("usage: node tests/viewer/serve.mjs AVATAR.glb [PORT]");
    process.exit(2);
  }
  const server = await serve(avatar, Number(port ?? 8173));
  console.log(`open http://127.0.0.1:${server.address().port}/?file=avatar.glb (Ctrl-C to stop)`);
}
