// SPDX-License-Identifier: BSD-3-Clause
#include "smplcap/view/page.h"

#include <ATen/ATen.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "smplcap/core/error.h"
#include "smplcap/core/fs.h"
#include "smplcap/core/log.h"
#include "smplcap/io/gltf.h"
#include "smplcap/mocap/export.h"
#include "smplcap/mocap/world.h"

namespace smplcap::view {

namespace {
namespace fs = std::filesystem;

std::string base64(const void* data, size_t n) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* p = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < n; i += 3) {
    const unsigned v = (p[i] << 16) | (p[i + 1] << 8) | p[i + 2];
    out += k[(v >> 18) & 63], out += k[(v >> 12) & 63], out += k[(v >> 6) & 63], out += k[v & 63];
  }
  if (i + 1 == n) {
    const unsigned v = p[i] << 16;
    out += k[(v >> 18) & 63], out += k[(v >> 12) & 63], out += "==";
  } else if (i + 2 == n) {
    const unsigned v = (p[i] << 16) | (p[i + 1] << 8);
    out += k[(v >> 18) & 63], out += k[(v >> 12) & 63], out += k[(v >> 6) & 63], out += '=';
  }
  return out;
}
template <class T>
std::string b64(const std::vector<T>& v) {
  return base64(v.data(), v.size() * sizeof(T));
}
std::string js_module_url(const std::string& text) { return "data:text/javascript;base64," + base64(text.data(), text.size()); }

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '&') o += "&amp;";
    else if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}
std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (c == '<') o += "\\u003c";  // no "</script>" inside the page's JSON
    else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else o += c;
  }
  return o + "\"";
}

std::string npm_folder(const std::string& given) {
  if (!given.empty()) return given;
  const char* env = std::getenv("SMPLCAP_NPM_DIR");
  if (env && *env) return env;
  const char* home = std::getenv("HOME");
  return std::string(home ? home : ".") + "/.cache/smplcap/npm";
}

std::string read_three(const fs::path& three, const std::string& rel) {
  const fs::path p = three / rel;
  SMPLCAP_CHECK(fs::is_regular_file(p), IoError, p.string(),
                ": three.js is not there; the viewer page inlines it from the npm copy (./dev.sh deps installs the "
                "pinned three into $SMPLCAP_NPM_DIR, default ~/.cache/smplcap/npm; or `npm install --prefix DIR "
                "three@0.187.0` and pass that DIR as --npm-dir / npm_dir=)");
  return read_file(p.string());
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) s.replace(at, from.size(), to);
  return s;
}

/// The quality panel's rows: one per measure of the report, data-key = its field, data-value = its value
/// to 17 digits ("nan" / -1 when not measured, shown as "not measured").
std::string quality_rows(const io::CaptureReport& q) {
  std::string rows;
  auto row = [&](const char* key, const char* what, double v, bool measured, double shown, const char* unit, int digits) {
    char full[40], text[40];
    std::snprintf(full, sizeof full, "%.17g", v);
    std::snprintf(text, sizeof text, "%.*f", digits, shown);
    rows += std::string("<tr><td>") + what + "</td><td data-key=\"" + key + "\" data-value=\"" + full + "\">" +
            (measured ? std::string(text) + (*unit ? " " : "") + unit : std::string("not measured")) + "</td></tr>";
  };
  row("jitter", "jitter (joints' third difference)", q.jitter, std::isfinite(q.jitter), q.jitter, "m/s&sup3;", 2);
  row("foot_sliding_mm", "foot sliding in contact", q.foot_sliding_mm, std::isfinite(q.foot_sliding_mm), q.foot_sliding_mm,
      "mm/frame", 2);
  row("below_floor_fraction", "time below the floor", q.below_floor_fraction, std::isfinite(q.below_floor_fraction),
      100 * q.below_floor_fraction, "% of frames", 1);
  row("floor_tilt_deg", "floor tilt against the camera", q.floor_tilt_deg, std::isfinite(q.floor_tilt_deg),
      q.floor_tilt_deg, "&deg;", 1);
  row("contact_frames", "frames with a foot in contact", static_cast<double>(q.contact_frames), q.contact_frames >= 0,
      static_cast<double>(q.contact_frames), "", 0);
  row("detections_flagged", "rejected detections (repaired frames)", static_cast<double>(q.detections_flagged),
      q.detections_flagged >= 0, static_cast<double>(q.detections_flagged), "", 0);
  row("frames_missing", "frames not decoded", static_cast<double>(q.frames_missing), true,
      static_cast<double>(q.frames_missing), "", 0);
  return rows;
}

constexpr const char* kHead = R"HTML(<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="generator" content="smplcap (view/page.h)">
<title>@TITLE@</title>
<script>
// Errors of the page, for anyone checking it (python/tests/test_export.py reads them).
window.smplcapErrors = [];
addEventListener('error', (e) => window.smplcapErrors.push(String(e.message || e)));
addEventListener('unhandledrejection', (e) => window.smplcapErrors.push(String(e.reason)));
for (const level of ['error', 'warn']) {
  const log = console[level].bind(console);
  console[level] = (...a) => { window.smplcapErrors.push(level + ': ' + a.map(String).join(' ')); log(...a); };
}
</script>
<style>
body { font-family: sans-serif; margin: 0 12px; background: #f2f2f2; color: #222; }
#top { display: flex; flex-wrap: wrap; gap: 8px; align-items: flex-start; }
#view { width: 640px; height: 480px; background: #ededed; }
video { width: 640px; max-height: 480px; background: #000; }
#controls { margin: 8px 0; display: flex; gap: 8px; align-items: center; }
#slider { width: 640px; }
.plots { display: flex; flex-wrap: wrap; gap: 8px; }
.plots figure { margin: 0; } .plots img { max-width: 420px; border: 1px solid #ccc; background: #fff; }
#side { display: flex; gap: 16px; flex-wrap: wrap; align-items: flex-start; }
#quality { border-collapse: collapse; } #quality td { padding: 1px 8px; border-bottom: 1px solid #ddd; }
#contact-strip { width: 640px; height: 28px; background: #fff; border: 1px solid #ccc; }
</style>
<script type="importmap">@IMPORTMAP@</script>
</head><body>
<h3>@TITLE@</h3>
<div id="top"><canvas id="view" width="640" height="480"></canvas>@VIDEO@</div>
<div id="controls"><button id="play">play</button><input id="slider" type="range" min="0" max="@LAST@" value="0" step="1"><span id="label"></span></div>
<p id="info">@INFO@</p>
<div id="side"><div id="contacts">@CONTACTS@</div><table id="quality"><caption>quality (no ground truth; docs/video.md)</caption>@QUALITY@</table></div>
<div class="plots">@PLOTS@</div>
<script type="application/json" id="capture">@DATA@</script>
<pre id="selftest"></pre>
)HTML";

constexpr const char* kScript = R"JS(<script type="module">
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
const D = JSON.parse(document.getElementById('capture').textContent);
const bytes = (s) => Uint8Array.from(atob(s), (c) => c.charCodeAt(0)).buffer;
const f32 = (s) => new Float32Array(bytes(s));
const canvas = document.getElementById('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(canvas.width, canvas.height, false);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0.93, 0.93, 0.93);
scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.0));
const sun = new THREE.DirectionalLight(0xffffff, 1.5);
sun.position.set(2, 5, 3);
scene.add(sun);

// The skeleton and the skinned mesh (mocap::motion_to_gltf's arrays).
const bones = D.names.map((n, i) => { const b = new THREE.Bone(); b.name = n; b.position.fromArray(D.offsets, 3 * i); return b; });
D.parents.forEach((p, i) => { if (p >= 0) bones[p].add(bones[i]); });
const geo = new THREE.BufferGeometry();
geo.setAttribute('position', new THREE.BufferAttribute(f32(D.positions), 3));
geo.setAttribute('normal', new THREE.BufferAttribute(f32(D.normals), 3));
geo.setIndex(new THREE.BufferAttribute(new Uint32Array(bytes(D.indices)), 1));
geo.setAttribute('skinIndex', new THREE.Uint16BufferAttribute(new Uint16Array(bytes(D.joints)), 4));
geo.setAttribute('skinWeight', new THREE.BufferAttribute(f32(D.weights), 4));
const color = new THREE.Color().setRGB(D.color[0], D.color[1], D.color[2], THREE.SRGBColorSpace);
const mesh = new THREE.SkinnedMesh(geo, new THREE.MeshStandardMaterial({ color, roughness: 0.7, side: THREE.DoubleSide }));
mesh.add(bones[0]);
mesh.updateMatrixWorld(true);
mesh.bind(new THREE.Skeleton(bones));
mesh.frustumCulled = false;
scene.add(mesh);
const rot = D.rotations.map(f32), root = f32(D.root);
const T = D.frames;

// The floor, the root's path on it, and a marker under the pelvis.
const lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
const path = [];
for (let f = 0; f < T; ++f) {
  const x = root[3 * f], z = root[3 * f + 2];
  lo[0] = Math.min(lo[0], x); hi[0] = Math.max(hi[0], x); lo[1] = Math.min(lo[1], z); hi[1] = Math.max(hi[1], z);
  path.push(new THREE.Vector3(x, 0.003, z));
}
const cx = (lo[0] + hi[0]) / 2, cz = (lo[1] + hi[1]) / 2;
const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], 1.0);
const size = Math.ceil(extent + 3);
const floor = new THREE.Mesh(new THREE.PlaneGeometry(size, size), new THREE.MeshBasicMaterial({ color: 0xd6d6d6 }));
floor.rotation.x = -Math.PI / 2;
floor.position.set(cx, -0.001, cz);
scene.add(floor);
const grid = new THREE.GridHelper(size, size, 0x999999, 0xbbbbbb);
grid.position.set(cx, 0, cz);
scene.add(grid);
scene.add(new THREE.Line(new THREE.BufferGeometry().setFromPoints(path), new THREE.LineBasicMaterial({ color: 0xe07000 })));
const marker = new THREE.Mesh(new THREE.RingGeometry(0.06, 0.1, 24), new THREE.MeshBasicMaterial({ color: 0xd00000, side: THREE.DoubleSide }));
marker.rotation.x = -Math.PI / 2;
scene.add(marker);

// Foot contacts (CaptureResult::contacts): a green disc on the floor under each foot in contact,
// and the contact strip (left row above, right below) with the time cursor.
const contacts = D.contacts ? new Uint8Array(bytes(D.contacts)) : null, feet = D.contacts ? f32(D.feet) : null;
const footMarks = [0, 1].map(() => {
  const m = new THREE.Mesh(new THREE.CircleGeometry(0.12, 24), new THREE.MeshBasicMaterial({ color: 0x00c000, side: THREE.DoubleSide }));
  m.rotation.x = -Math.PI / 2; m.visible = false; scene.add(m); return m;
});
const strip = document.getElementById('contact-strip'), now = document.getElementById('contact-now');
function drawStrip() {
  if (!strip) return;
  const g = strip.getContext('2d'), w = strip.width, h = strip.height;
  g.fillStyle = '#fff'; g.fillRect(0, 0, w, h);
  g.fillStyle = '#00c000';
  for (let f = 0; f < T; ++f)
    for (let k = 0; k < 2; ++k)
      if (contacts[2 * f + k]) g.fillRect(Math.floor(f * w / T), k * h / 2 + 1, Math.max(1, Math.ceil(w / T)), h / 2 - 2);
  g.fillStyle = '#d00000'; g.fillRect(Math.floor((frame + 0.5) * w / T) - 1, 0, 2, h);
}
function setContacts() {
  if (!contacts) return;
  const side = ['left', 'right'], on = [];
  for (let k = 0; k < 2; ++k) {
    const c = contacts[2 * frame + k] !== 0;
    footMarks[k].visible = c;
    footMarks[k].position.set(feet[6 * frame + 3 * k], 0.002, feet[6 * frame + 3 * k + 2]);
    if (c) on.push(side[k]);
  }
  now.textContent = on.length ? `in contact: ${on.join(', ')}` : 'no foot in contact';
  now.dataset.frame = String(frame); now.dataset.contacts = String(on.length);
  drawStrip();
}

const camera = new THREE.PerspectiveCamera(45, canvas.width / canvas.height, 0.05, 100);
camera.position.set(cx + 0.3 * extent, 1.6 + 0.4 * extent, cz + 2.2 + 1.3 * extent);
const controls = new OrbitControls(camera, canvas);
controls.target.set(cx, 0.9, cz);
controls.update();
controls.addEventListener('change', () => renderer.render(scene, camera));

const slider = document.getElementById('slider'), label = document.getElementById('label');
const video = document.getElementById('video');
let frame = 0;
function setFrame(f, fromVideo) {
  frame = Math.max(0, Math.min(T - 1, f | 0));
  for (let j = 0; j < bones.length; ++j) bones[j].quaternion.fromArray(rot[j], 4 * frame);
  bones[0].position.fromArray(root, 3 * frame);
  marker.position.set(root[3 * frame], 0.004, root[3 * frame + 2]);
  setContacts();
  slider.value = String(frame);
  label.textContent = `frame ${frame} / ${T - 1}, ${(frame / D.fps).toFixed(2)} s`;
  if (video && !fromVideo && video.readyState > 0) video.currentTime = Math.min(video.duration || 0, (frame + 0.5) / D.fps);
  renderer.render(scene, camera);
}
slider.addEventListener('input', () => setFrame(Number(slider.value)));
let playing = false, t0 = 0, f0 = 0;
function tick(now) {
  if (!playing) return;
  const f = f0 + Math.floor((now - t0) / 1000 * D.fps);
  if (f >= T) { playing = false; document.getElementById('play').textContent = 'play'; return; }
  setFrame(f);
  requestAnimationFrame(tick);
}
document.getElementById('play').addEventListener('click', (e) => {
  playing = !playing;
  e.target.textContent = playing ? 'pause' : 'play';
  if (playing) { t0 = performance.now(); f0 = frame >= T - 1 ? 0 : frame; requestAnimationFrame(tick); }
});
setFrame(0);

// Self-check (page.html#selftest): pixels of the mesh colour in the canvas at the first frame, and
// how many pixels change when the slider moves to the middle frame, written into #selftest.
if (location.hash === '#selftest') {
  const gl = renderer.getContext();
  const grab = () => { const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight; const p = new Uint8Array(w * h * 4); gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, p); return p; };
  const meshy = (p) => { let n = 0; for (let i = 0; i < p.length; i += 4) if (p[i + 2] > p[i] + 40 && p[i + 2] >= p[i + 1]) ++n; return n; };
  const a = grab();
  slider.value = String(Math.floor(T / 2));
  slider.dispatchEvent(new Event('input'));
  const b = grab();
  let changed = 0;
  for (let i = 0; i < a.length; i += 4) if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 30) ++changed;
  // The contact markers: green pixels at the first frame with a foot in contact and at the first without.
  const green = (p) => { let n = 0; for (let i = 0; i < p.length; i += 4) if (p[i + 1] > p[i] + 80 && p[i + 1] > p[i + 2] + 80) ++n; return n; };
  const middle = frame, at = (want) => { if (!contacts) return -1; for (let f = 0; f < T; ++f) if ((contacts[2 * f] || contacts[2 * f + 1]) === want) return f; return -1; };
  const withContact = at(1), without = at(0);
  let greenWith = -1, greenWithout = -1;
  if (withContact >= 0) { setFrame(withContact); greenWith = green(grab()); }
  if (without >= 0) { setFrame(without); greenWithout = green(grab()); }
  setFrame(middle);
  document.getElementById('selftest').textContent = JSON.stringify({
    mesh_pixels_first: meshy(a), mesh_pixels_middle: meshy(b), changed_pixels: changed, frame: frame,
    contact_frame: withContact, green_pixels_contact: greenWith, free_frame: without, green_pixels_free: greenWithout,
    pixels: a.length / 4, errors: window.smplcapErrors, revision: THREE.REVISION });
}
</script>
</body></html>
)JS";
}  // namespace

std::string write_page(const body::SMPL& model, const io::CaptureResult& r, const std::string& path,
                       const PageOptions& o) {
  SMPLCAP_CHECK(!path.empty(), ConfigError, "view: the page's path (--out / out=) is empty");
  SMPLCAP_CHECK(o.color().size() == 3, ConfigError, "view: color should be 3 numbers (RGB 0..1), got ", o.color().size());
  SMPLCAP_CHECK(r.num_frames() >= 1, ConfigError, r.source.empty() ? std::string("capture result") : r.source,
                ": no frames to show");
  const fs::path npm = npm_folder(o.npm_dir());
  const fs::path three = npm / "node_modules" / "three";
  std::string core = read_three(three, "build/three.core.js");
  std::string module = read_three(three, "build/three.module.js");
  std::string orbit = read_three(three, "examples/jsm/controls/OrbitControls.js");
  module = replace_all(module, "'./three.core.js'", "'three/core'");
  std::ostringstream imap;
  imap << "{\"imports\": {\"three\": \"" << js_module_url(module) << "\", \"three/core\": \"" << js_module_url(core)
       << "\", \"three/addons/controls/OrbitControls.js\": \"" << js_module_url(orbit) << "\"}}";

  mocap::WorldMotion w = mocap::world_motion(model, r, o.root());
  // The page skins on the GPU without the pose correctives (a few mm; 17 MB of morph targets).
  const io::GltfScene s =
      mocap::motion_to_gltf(model, w.betas, w.poses, w.transl, w.fps, mocap::ExportOptions().pose_correctives(false));
  std::ostringstream data;
  data.precision(9);
  data << "{\"frames\": " << r.num_frames() << ", \"fps\": " << w.fps << ", \"names\": [";
  for (size_t j = 0; j < s.nodes.size(); ++j) data << (j ? ", " : "") << json_string(s.nodes[j].name);
  data << "], \"parents\": [";
  for (size_t j = 0; j < s.nodes.size(); ++j) data << (j ? ", " : "") << s.nodes[j].parent;
  data << "], \"offsets\": [";
  for (size_t j = 0; j < s.nodes.size(); ++j)
    for (int c = 0; c < 3; ++c) data << (j || c ? ", " : "") << s.nodes[j].translation[static_cast<size_t>(c)];
  data << "], \"color\": [" << o.color()[0] << ", " << o.color()[1] << ", " << o.color()[2] << "]";
  data << ", \"positions\": \"" << b64(s.mesh.positions) << "\", \"normals\": \"" << b64(s.mesh.normals)
       << "\", \"indices\": \"" << b64(s.mesh.indices) << "\", \"joints\": \"" << b64(s.mesh.joints)
       << "\", \"weights\": \"" << b64(s.mesh.weights) << "\", \"rotations\": [";
  std::string root;
  bool first = true;
  for (const auto& c : s.channels) {
    if (c.path == "rotation") {
      data << (first ? "" : ", ") << "\"" << b64(c.values) << "\"";
      first = false;
    } else {
      root = b64(c.values);
    }
  }
  data << "], \"root\": \"" << root << "\"";
  // The contacts [N, 2] (0/1 bytes) and the ankles in the page's world frame [N, 2, 3] under them.
  const bool has_contacts = r.contacts.defined() && r.contacts.numel() > 0;
  if (has_contacts) {
    SMPLCAP_CHECK(r.contacts.dim() == 2 && r.contacts.size(0) == r.num_frames() && r.contacts.size(1) == 2, ConfigError,
                  r.source.empty() ? std::string("capture result") : r.source, ": contacts must be [N, 2] = [",
                  r.num_frames(), ", 2], got ", r.contacts.sizes());
    const at::Tensor c = r.contacts.ne(0).to(at::kByte).contiguous().cpu();
    const at::Tensor feet = w.joints.index_select(1, at::tensor(std::vector<int64_t>{mocap::kLeftFootJoint, mocap::kRightFootJoint}))
                                .to(at::kFloat).contiguous().cpu();
    data << ", \"contacts\": \"" << base64(c.data_ptr(), static_cast<size_t>(c.numel())) << "\", \"feet\": \""
         << base64(feet.data_ptr(), static_cast<size_t>(feet.numel()) * sizeof(float)) << "\"";
  } else {
    data << ", \"contacts\": null";
  }
  data << "}";

  const std::string title = !o.title().empty() ? o.title()
                            : !r.source.empty() ? fs::path(r.source).filename().string() + " — smplcap"
                                                : std::string("capture — smplcap");
  std::string video;
  if (!o.video().empty()) {
    std::error_code ec;
    fs::path rel = fs::relative(fs::absolute(o.video()), fs::absolute(fs::path(path)).parent_path(), ec);
    if (ec || rel.empty()) rel = fs::absolute(o.video());
    std::string url;
    for (char c : rel.generic_string()) {
      if (std::isalnum(static_cast<unsigned char>(c)) || std::strchr("-._~/", c)) url += c;
      else {
        char b[4];
        std::snprintf(b, sizeof b, "%%%02X", static_cast<unsigned char>(c));
        url += b;
      }
    }
    video = "<video id=\"video\" src=\"" + html_escape(url) + "\" muted playsinline preload=\"auto\"></video>";
  }
  std::string plots;
  for (const auto& p : o.plots()) {
    const std::string bytes = read_file(p);
    plots += "<figure><img alt=\"" + html_escape(fs::path(p).filename().string()) + "\" src=\"data:image/png;base64," +
             base64(bytes.data(), bytes.size()) + "\"><figcaption>" + html_escape(fs::path(p).stem().string()) +
             "</figcaption></figure>";
  }
  std::ostringstream info;
  info.precision(4);
  info << r.num_frames() << " frames at " << w.fps << " fps; world frame y up, metres, floor y = 0"
       << (w.metric ? "" : " (the subject's height unknown: scale as the recovered shape)")
       << "; drag to turn the view, scroll to zoom.";
  std::string contacts;
  if (has_contacts) {
    const int64_t any = r.contacts.ne(0).any(1).sum().item<int64_t>();
    contacts = "<b>foot contacts</b> (green: left row, right row; red: now) <span id=\"contact-now\"></span><br>"
               "<canvas id=\"contact-strip\" width=\"640\" height=\"28\" data-frames-in-contact=\"" +
               std::to_string(any) + "\"></canvas>";
  } else {
    contacts = "<span id=\"no-contacts\">No foot contacts in this result (not assessed, or no floor was found: "
               "mocap::assess_world).</span>";
  }
  std::string html = kHead;
  html = replace_all(html, "@TITLE@", html_escape(title));
  html = replace_all(html, "@LAST@", std::to_string(r.num_frames() - 1));
  html = replace_all(html, "@VIDEO@", video);
  html = replace_all(html, "@INFO@", html_escape(info.str()));
  html = replace_all(html, "@PLOTS@", plots);
  html = replace_all(html, "@CONTACTS@", contacts);
  html = replace_all(html, "@QUALITY@", quality_rows(r.report));
  // Last: the big blocks (their base64 never holds a placeholder, but no need to scan them).
  const size_t at_map = html.find("@IMPORTMAP@");
  html.replace(at_map, 11, imap.str());
  const size_t at_data = html.find("@DATA@");
  html.replace(at_data, 6, data.str());
  html += kScript;
  write_file_atomically(path, html);
  return path;
}

std::string write_folder_page(const std::string& dir_in, const std::string& out, const std::string& model,
                              PageOptions o) {
  fs::path dir = dir_in, result = fs::path(dir_in) / "result.h5";
  if (fs::is_regular_file(dir_in)) {
    result = dir_in;
    dir = fs::path(dir_in).parent_path();
    if (dir.empty()) dir = ".";
  }
  SMPLCAP_CHECK(fs::is_regular_file(result), IoError, dir_in,
                ": no capture result there (expected a capture folder with result.h5, or a result .h5 file)");
  io::CaptureResult r = io::read_capture_result(result.string());
  body::SMPL m = mocap::load_result_model(r, model);
  if (o.video().empty()) {
    for (const char* name : {"overlay.mp4", "overlay.avi"})
      if (fs::is_regular_file(dir / name)) {
        o.video((dir / name).string());
        break;
      }
  }
  if (o.plots().empty()) {
    std::vector<std::string> pngs;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && file_extension(e.path().string()) == ".png") pngs.push_back(e.path().string());
    std::sort(pngs.begin(), pngs.end());
    o.plots(pngs);
  }
  const std::string path = out.empty() ? (dir / "view.html").string() : out;
  return write_page(m, r, path, o);
}

}  // namespace smplcap::view
