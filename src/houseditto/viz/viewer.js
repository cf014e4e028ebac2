// houseditto offline point-cloud viewer. Inlined into the page by houseditto.viz.html_viewer.
// No network access of any kind: all data comes from the JSON block #hd-data in the same page.
// Renders with WebGL1 (gl.POINTS / gl.LINES); falls back to a canvas-2D z-buffered splatter.
(function () {
  "use strict";
  var body = document.body;
  var data = JSON.parse(document.getElementById("hd-data").textContent);
  var canvas = document.getElementById("hd-canvas");
  var QMAX = 65535;
  var FOVY = 50 * Math.PI / 180;
  var BG = [data.bg[0] / 255, data.bg[1] / 255, data.bg[2] / 255];

  function b64bytes(s) {
    var bin = atob(s), n = bin.length, out = new Uint8Array(n);
    for (var i = 0; i < n; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  var littleEndian = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;
  var IDENTITY = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];

  // Geometry is kept relative to the bbox centre so float32 keeps precision far from the origin.
  var ext = [0, 1, 2].map(function (i) { return data.scale[i] * QMAX; });
  var center = [0, 1, 2].map(function (i) { return data.bmin[i] + ext[i] / 2; });
  var off = [-ext[0] / 2, -ext[1] / 2, -ext[2] / 2];
  var radius = 0.5 * Math.sqrt(ext[0] * ext[0] + ext[1] * ext[1] + ext[2] * ext[2]);
  if (!(radius > 1e-9)) radius = 0.5;

  var layers = data.layers.map(function (L) {
    var qb = b64bytes(L.q);
    if (!littleEndian) {
      for (var i = 0; i + 1 < qb.length; i += 2) { var t = qb[i]; qb[i] = qb[i + 1]; qb[i + 1] = t; }
    }
    return { n: L.n, visible: !!L.visible, q: new Uint16Array(qb.buffer, 0, L.n * 3), c: b64bytes(L.c),
      joint: L.joint || null, value: 0, model: IDENTITY };
  });
  var lineP = new Float32Array(data.lines.p.length);
  for (var li = 0; li < lineP.length; li++) lineP[li] = data.lines.p[li] - center[li % 3];
  var lineC = new Float32Array(data.lines.c);
  var nLineV = lineP.length / 3;

  // ---- camera: z-up turntable around `target` (local coordinates) ----
  var cam = {};
  function resetView() {
    var aspect = Math.max(canvas.clientWidth, 1) / Math.max(canvas.clientHeight, 1);
    var half = Math.min(FOVY / 2, Math.atan(Math.tan(FOVY / 2) * aspect));
    cam.target = [0, 0, 0];
    cam.yaw = -Math.PI / 3;
    cam.pitch = 35 * Math.PI / 180;
    cam.dist = 1.05 * radius / Math.sin(half);
  }

  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function norm(a) { var l = Math.sqrt(dot(a, a)) || 1; return [a[0] / l, a[1] / l, a[2] / l]; }
  function mul4(a, b) {  // column-major a * b
    var m = new Float32Array(16);
    for (var c = 0; c < 4; c++) {
      for (var r = 0; r < 4; r++) {
        var s = 0;
        for (var k = 0; k < 4; k++) s += a[k * 4 + r] * b[c * 4 + k];
        m[c * 4 + r] = s;
      }
    }
    return m;
  }

  // A part layer moves rigidly with its joint: rotation about the axis through the pivot
  // (revolute, radians) or translation along the axis (prismatic, metres), in centred coordinates.
  function jointMatrix(J, v) {
    var u = norm(J.axis), p = sub(J.pivot, center);
    if (J.type === "prismatic") return [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, u[0] * v, u[1] * v, u[2] * v, 1];
    var c = Math.cos(v), s = Math.sin(v), t = 1 - c, x = u[0], y = u[1], z = u[2];
    var R = [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
      [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
      [t * x * z - s * y, t * y * z + s * x, t * z * z + c]];
    var tr = [0, 1, 2].map(function (i) { return p[i] - (R[i][0] * p[0] + R[i][1] * p[1] + R[i][2] * p[2]); });
    return [R[0][0], R[1][0], R[2][0], 0, R[0][1], R[1][1], R[2][1], 0, R[0][2], R[1][2], R[2][2], 0,
      tr[0], tr[1], tr[2], 1];
  }

  function cameraFrame() {
    var cp = Math.cos(cam.pitch), t = cam.target;
    var eye = [t[0] + cam.dist * cp * Math.cos(cam.yaw), t[1] + cam.dist * cp * Math.sin(cam.yaw),
      t[2] + cam.dist * Math.sin(cam.pitch)];
    var z = norm(sub(eye, t)), x = norm(cross([0, 0, 1], z)), y = cross(z, x);
    return { eye: eye, x: x, y: y, z: z };
  }

  function mvpMatrix(w, h) {
    var f = cameraFrame(), e = f.eye, x = f.x, y = f.y, z = f.z;
    var view = [x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
      -dot(x, e), -dot(y, e), -dot(z, e), 1];
    var tl = Math.sqrt(dot(cam.target, cam.target));
    var far = cam.dist + tl + 2.5 * radius, near = Math.max(cam.dist * 0.01, far * 1e-5);
    var fy = 1 / Math.tan(FOVY / 2), aspect = w / Math.max(h, 1);
    var proj = [fy / aspect, 0, 0, 0, 0, fy, 0, 0, 0, 0, (far + near) / (near - far), -1,
      0, 0, 2 * far * near / (near - far), 0];
    return mul4(proj, view);
  }

  // ---- WebGL1 renderer ----
  var VS = "attribute vec3 a_pos; attribute vec3 a_col; uniform mat4 u_mvp; uniform vec3 u_off;" +
    "uniform vec3 u_ext; uniform float u_size; varying vec3 v_col;" +
    "void main() { gl_Position = u_mvp * vec4(u_off + a_pos * u_ext, 1.0); gl_PointSize = u_size;" +
    " v_col = a_col; }";
  var FS = "precision mediump float; varying vec3 v_col; void main() { gl_FragColor = vec4(v_col, 1.0); }";

  function initGL(cv) {
    var gl = null, opts = { antialias: false, preserveDrawingBuffer: true };
    try {
      gl = cv.getContext("webgl", opts) || cv.getContext("experimental-webgl", opts);
    } catch (err) { gl = null; }
    if (!gl) return null;
    function shader(type, src) {
      var s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      return gl.getShaderParameter(s, gl.COMPILE_STATUS) ? s : null;
    }
    var vs = shader(gl.VERTEX_SHADER, VS), fs = shader(gl.FRAGMENT_SHADER, FS);
    if (!vs || !fs) return null;
    var prog = gl.createProgram();
    gl.attachShader(prog, vs);
    gl.attachShader(prog, fs);
    gl.linkProgram(prog);
    if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) return null;
    var aPos = gl.getAttribLocation(prog, "a_pos"), aCol = gl.getAttribLocation(prog, "a_col");
    var uMvp = gl.getUniformLocation(prog, "u_mvp"), uOff = gl.getUniformLocation(prog, "u_off");
    var uExt = gl.getUniformLocation(prog, "u_ext"), uSize = gl.getUniformLocation(prog, "u_size");
    function buffer(arr) {
      var b = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, b);
      gl.bufferData(gl.ARRAY_BUFFER, arr, gl.STATIC_DRAW);
      return b;
    }
    var bufs = layers.map(function (L) { return L.n ? { q: buffer(L.q), c: buffer(L.c) } : null; });
    var lineBufs = nLineV ? { p: buffer(lineP), c: buffer(lineC) } : null;
    if (gl.getError() !== gl.NO_ERROR) return null;
    gl.enableVertexAttribArray(aPos);
    gl.enableVertexAttribArray(aCol);
    var maxSize = gl.getParameter(gl.ALIASED_POINT_SIZE_RANGE);
    maxSize = maxSize ? maxSize[1] : 64;
    return {
      kind: "webgl",
      draw: function (mvp, w, h, ps) {
        gl.viewport(0, 0, w, h);
        gl.clearColor(BG[0], BG[1], BG[2], 1);
        gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
        gl.useProgram(prog);
        gl.uniform1f(uSize, Math.min(ps, maxSize));
        gl.enable(gl.DEPTH_TEST);
        gl.uniform3fv(uOff, off);
        gl.uniform3fv(uExt, ext);
        var drawn = 0;
        for (var i = 0; i < layers.length; i++) {
          if (!layers[i].visible || !bufs[i]) continue;
          gl.uniformMatrix4fv(uMvp, false, mul4(mvp, layers[i].model));
          gl.bindBuffer(gl.ARRAY_BUFFER, bufs[i].q);
          gl.vertexAttribPointer(aPos, 3, gl.UNSIGNED_SHORT, true, 0, 0);
          gl.bindBuffer(gl.ARRAY_BUFFER, bufs[i].c);
          gl.vertexAttribPointer(aCol, 3, gl.UNSIGNED_BYTE, true, 0, 0);
          gl.drawArrays(gl.POINTS, 0, layers[i].n);
          drawn += layers[i].n;
        }
        if (lineBufs) {  // arrows are drawn on top of the cloud
          gl.disable(gl.DEPTH_TEST);
          gl.uniformMatrix4fv(uMvp, false, mvp);
          gl.uniform3fv(uOff, [0, 0, 0]);
          gl.uniform3fv(uExt, [1, 1, 1]);
          gl.bindBuffer(gl.ARRAY_BUFFER, lineBufs.p);
          gl.vertexAttribPointer(aPos, 3, gl.FLOAT, false, 0, 0);
          gl.bindBuffer(gl.ARRAY_BUFFER, lineBufs.c);
          gl.vertexAttribPointer(aCol, 3, gl.FLOAT, false, 0, 0);
          gl.drawArrays(gl.LINES, 0, nLineV);
        }
        return drawn;
      }
    };
  }

  // ---- canvas-2D fallback: project on the CPU, square splats with a z-buffer ----
  function init2D(cv) {
    var ctx = null;
    try { ctx = cv.getContext("2d"); } catch (err) { ctx = null; }
    if (!ctx) return null;
    var img = null, zbuf = null, W = 0, H = 0;
    var bg = data.bg;
    function project(m, x, y, z) {
      var cw = m[3] * x + m[7] * y + m[11] * z + m[15];
      if (cw <= 1e-12) return null;
      return [(m[0] * x + m[4] * y + m[8] * z + m[12]) / cw, (m[1] * x + m[5] * y + m[9] * z + m[13]) / cw];
    }
    return {
      kind: "canvas2d",
      draw: function (mvp, w, h, ps) {
        var m = mvp;
        if (w !== W || h !== H || !img) {
          img = ctx.createImageData(w, h);
          zbuf = new Float32Array(w * h);
          W = w;
          H = h;
        }
        var px = img.data, np = w * h, j, k;
        for (j = 0, k = 0; j < np; j++, k += 4) {
          px[k] = bg[0]; px[k + 1] = bg[1]; px[k + 2] = bg[2]; px[k + 3] = 255;
        }
        zbuf.fill(Infinity);
        var s = Math.max(1, Math.round(ps)), h0 = (s - 1) >> 1;
        var sx = ext[0] / QMAX, sy = ext[1] / QMAX, sz = ext[2] / QMAX;
        var drawn = 0;
        for (var li = 0; li < layers.length; li++) {
          var L = layers[li];
          if (!L.visible) continue;
          drawn += L.n;
          m = mul4(mvp, L.model);
          var q = L.q, c = L.c;
          for (var i = 0; i < L.n; i++) {
            var x = off[0] + q[3 * i] * sx, y = off[1] + q[3 * i + 1] * sy, z = off[2] + q[3 * i + 2] * sz;
            var cw = m[3] * x + m[7] * y + m[11] * z + m[15];
            if (cw <= 1e-12) continue;
            var nz = (m[2] * x + m[6] * y + m[10] * z + m[14]) / cw;
            if (nz < -1 || nz > 1) continue;
            var ix = Math.floor(((m[0] * x + m[4] * y + m[8] * z + m[12]) / cw * 0.5 + 0.5) * w) - h0;
            var iy = Math.floor((0.5 - (m[1] * x + m[5] * y + m[9] * z + m[13]) / cw * 0.5) * h) - h0;
            if (ix >= w || iy >= h || ix + s <= 0 || iy + s <= 0) continue;
            for (var dy = 0; dy < s; dy++) {
              var yy = iy + dy;
              if (yy < 0 || yy >= h) continue;
              for (var dx = 0; dx < s; dx++) {
                var xx = ix + dx;
                if (xx < 0 || xx >= w) continue;
                var idx = yy * w + xx;
                if (nz >= zbuf[idx]) continue;
                zbuf[idx] = nz;
                px[4 * idx] = c[3 * i]; px[4 * idx + 1] = c[3 * i + 1]; px[4 * idx + 2] = c[3 * i + 2];
              }
            }
          }
        }
        ctx.putImageData(img, 0, 0);
        m = mvp;
        ctx.lineWidth = Math.max(1, window.devicePixelRatio || 1);
        for (var v = 0; v + 1 < nLineV; v += 2) {
          var a = project(m, lineP[3 * v], lineP[3 * v + 1], lineP[3 * v + 2]);
          var b = project(m, lineP[3 * v + 3], lineP[3 * v + 4], lineP[3 * v + 5]);
          if (!a || !b) continue;
          ctx.strokeStyle = "rgb(" + Math.round(lineC[3 * v] * 255) + "," + Math.round(lineC[3 * v + 1] * 255) +
            "," + Math.round(lineC[3 * v + 2] * 255) + ")";
          ctx.beginPath();
          ctx.moveTo((a[0] * 0.5 + 0.5) * w, (0.5 - a[1] * 0.5) * h);
          ctx.lineTo((b[0] * 0.5 + 0.5) * w, (0.5 - b[1] * 0.5) * h);
          ctx.stroke();
        }
        return drawn;
      }
    };
  }

  // ---- renderer selection (a canvas that handed out a WebGL context cannot give a 2D one) ----
  var renderer = initGL(canvas);
  if (!renderer) {
    var fresh = canvas.cloneNode(false);
    canvas.parentNode.replaceChild(fresh, canvas);
    canvas = fresh;
    renderer = init2D(canvas);
  }
  body.dataset.renderer = renderer ? renderer.kind : "none";

  // ---- drawing ----
  var sizeInput = document.getElementById("hd-size");
  var pending = false;
  function draw() {
    pending = false;
    var dpr = window.devicePixelRatio || 1;
    var w = Math.max(1, Math.floor(canvas.clientWidth * dpr)), h = Math.max(1, Math.floor(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) {
      canvas.width = w;
      canvas.height = h;
    }
    var drawn = 0;
    if (renderer) drawn = renderer.draw(mvpMatrix(w, h), w, h, parseFloat(sizeInput.value) * dpr);
    body.dataset.pointsDrawn = String(drawn);
    body.dataset.ready = "1";
  }
  function requestDraw() {
    if (pending) return;
    pending = true;
    var once = function () { if (pending) draw(); };
    window.requestAnimationFrame(once);
    window.setTimeout(once, 100);  // some headless/background modes starve requestAnimationFrame
  }

  function updateCount() {
    var n = 0;
    layers.forEach(function (L) { if (L.visible) n += L.n; });
    var el = document.getElementById("hd-count");
    if (el) el.textContent = String(n);
  }

  // ---- controls ----
  var drag = null;
  canvas.addEventListener("contextmenu", function (e) { e.preventDefault(); });
  canvas.addEventListener("pointerdown", function (e) {
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.button === 1 || e.shiftKey };
    try { canvas.setPointerCapture(e.pointerId); } catch (err) { /* not capturable */ }
    e.preventDefault();
  });
  canvas.addEventListener("pointermove", function (e) {
    if (!drag) return;
    var dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) {
      var f = cameraFrame(), s = 2 * cam.dist * Math.tan(FOVY / 2) / Math.max(canvas.clientHeight, 1);
      for (var i = 0; i < 3; i++) cam.target[i] += (-dx * f.x[i] + dy * f.y[i]) * s;
    } else {
      cam.yaw -= dx * 0.008;
      cam.pitch = Math.max(-1.55, Math.min(1.55, cam.pitch + dy * 0.008));
    }
    requestDraw();
  });
  function endDrag() { drag = null; }
  canvas.addEventListener("pointerup", endDrag);
  canvas.addEventListener("pointercancel", endDrag);
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    var d = e.deltaY * (e.deltaMode === 1 ? 16 : e.deltaMode === 2 ? 400 : 1);
    cam.dist = Math.max(radius * 1e-3, Math.min(radius * 200, cam.dist * Math.exp(d * 0.0015)));
    requestDraw();
  }, { passive: false });
  document.getElementById("hd-reset").addEventListener("click", function () { resetView(); requestDraw(); });
  sizeInput.addEventListener("input", requestDraw);
  var boxes = document.querySelectorAll("input[data-layer]");
  for (var bi = 0; bi < boxes.length; bi++) {
    boxes[bi].checked = layers[parseInt(boxes[bi].getAttribute("data-layer"), 10)].visible;
    boxes[bi].addEventListener("change", function (e) {
      layers[parseInt(e.target.getAttribute("data-layer"), 10)].visible = e.target.checked;
      updateCount();
      requestDraw();
    });
  }
  window.addEventListener("resize", requestDraw);

  // ---- joints: one slider per part layer, and an animation of all of them ----
  function setJoint(i, v) {
    var L = layers[i];
    L.value = v;
    L.model = jointMatrix(L.joint, v);
    var shown = document.querySelector('span[data-joint-shown="' + i + '"]');
    if (shown) {  // degrees for a revolute joint, centimetres for a prismatic one
      shown.textContent = L.joint.type === "revolute" ? (v * 180 / Math.PI).toFixed(0) + "\u00b0" : (v * 100).toFixed(1) + " cm";
    }
    body.dataset.jointValues = layers.map(function (K) { return K.joint ? K.value.toFixed(4) : ""; }).join(",");
  }
  var sliders = document.querySelectorAll("input[data-joint]");
  for (var si = 0; si < sliders.length; si++) {
    sliders[si].addEventListener("input", function (e) {
      setJoint(parseInt(e.target.getAttribute("data-joint"), 10), parseFloat(e.target.value));
      requestDraw();
    });
  }
  var animate = document.getElementById("hd-animate"), timer = null, t0 = 0;
  if (animate) {
    animate.addEventListener("click", function () {
      if (timer) { window.clearInterval(timer); timer = null; return; }
      t0 = Date.now();
      timer = window.setInterval(function () {
        var f = 0.5 - 0.5 * Math.cos((Date.now() - t0) / 1000 * Math.PI);  // 0 → 1 → 0 every 2 s
        for (var k = 0; k < sliders.length; k++) {
          var i = parseInt(sliders[k].getAttribute("data-joint"), 10), J = layers[i].joint;
          var v = J.lower + f * (J.upper - J.lower);
          sliders[k].value = String(v);
          setJoint(i, v);
        }
        requestDraw();
      }, 40);
    });
  }

  layers.forEach(function (L, i) { if (L.joint) setJoint(i, L.joint.value || 0); });
  resetView();
  updateCount();
  draw();
})();
