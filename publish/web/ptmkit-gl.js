// ptmkit web viewer, part 1 of 2: the model's maths and WebGL2 programs. No build step, no
// network: this file, ptmkit-viewer.js and the site's own files are all the viewer needs.
//
// The formulas repeat model/basis.cpp (EvalBasis), model/model.h (the reconstructions) and
// render/derived.cpp (the derived modes) of ptmkit, as the GL renderer does (render/gl_shaders.cpp).
// The compact form they read is documented in ptmkit's docs/formats.md ("ptmkit-compact").
(function (global) {
  'use strict';
  const ptmkit = global.ptmkit || (global.ptmkit = {});

  // ---- basis weights (model/basis.cpp EvalBasis), in double -----------------------------
  const BASIS_TERMS = {ptm: 6, hsh4: 4, hsh9: 9, hsh16: 16};

  function basisWeights(basis, light) {
    const x = light[0], y = light[1], z = light[2];
    if (basis === 'ptm') return [x * x, y * y, x * y, x, y, 1];
    if (!(basis in BASIS_TERMS)) throw new Error('unknown basis ' + basis);
    const pi = Math.PI;
    const theta = Math.min(Math.acos(Math.min(1, Math.max(-1, z))), pi / 2 - 0.04);
    let phi = Math.atan2(y, x);
    if (phi < 0) phi += 2 * pi;
    const c = Math.cos(theta), q = c - c * c, sq = Math.sqrt(q), t = 2 * c - 1;
    const w = [1 / Math.sqrt(2 * pi), Math.sqrt(6 / pi) * Math.cos(phi) * sq, Math.sqrt(3 / (2 * pi)) * t,
      Math.sqrt(6 / pi) * Math.sin(phi) * sq];
    if (basis === 'hsh4') return w;
    const k2 = Math.sqrt(30 / pi);
    w.push(k2 * Math.cos(2 * phi) * -q, k2 * Math.cos(phi) * t * sq, Math.sqrt(5 / (2 * pi)) * (1 - 6 * c + 6 * c * c),
      k2 * Math.sin(phi) * t * sq, k2 * Math.sin(2 * phi) * -q);
    if (basis === 'hsh9') return w;
    const s = 2 * sq;
    const p30 = 0.5 * (5 * t * t * t - 3 * t), p31 = 1.5 * (5 * t * t - 1) * s, p32 = -15 * t * s * s,
      p33 = 15 * s * s * s;
    const k30 = Math.sqrt(7 / (2 * pi)), k31 = Math.sqrt(7 / (24 * pi)), k32 = Math.sqrt(7 / (240 * pi)),
      k33 = Math.sqrt(7 / (1440 * pi));
    w.push(k33 * p33 * Math.cos(3 * phi), k32 * p32 * Math.cos(2 * phi), k31 * p31 * Math.cos(phi), k30 * p30,
      k31 * p31 * Math.sin(phi), k32 * p32 * Math.sin(2 * phi), k33 * p33 * Math.sin(3 * phi));
    return w;
  }

  // ---- weight functions of the linear stage ----------------------------------------------
  // Each takes the JSON's "weights" object and a unit light, and returns, per entry of
  // spec.entries ([plane, output, ...]), the weight W[plane][output](light). Learned kinds add
  // theirs here (ptmkit.weightFunctions.NAME = function (spec, light) {...}).
  const weightFunctions = {
    basis(spec, light) {
      const w = basisWeights(spec.basis, light);
      return spec.entries.map((e) => w[e[2]]);
    },
    constant(spec) {  // A fixed linear map: entries [plane, output, weight].
      return spec.entries.map((e) => e[2]);
    },
  };

  // Effective per-light uniforms: out_j = B_j + sum_i t_{p_i} * W'_i, with t the texel (byte/255)
  // and the plane's scale and bias folded in (value = t * scale + bias).
  function linearUniforms(model, light) {
    const linear = model.reconstruction.linear;
    const fn = weightFunctions[linear.weights.function];
    const w = fn(linear.weights, light);
    const outputs = linear.outputs;
    const scaled = new Float32Array(w.length), bias = new Float32Array(outputs);
    const entries = linear.weights.entries;
    for (let i = 0; i < entries.length; ++i) {
      const plane = model.planes[entries[i][0]];
      scaled[i] = w[i] * plane.scale;
      bias[entries[i][1]] += w[i] * plane.bias;
    }
    if (linear.bias_function) {  // Optional light-dependent bias_c(l) (learned kinds).
      const b = weightFunctions[linear.bias_function.function](linear.bias_function, light);
      for (let j = 0; j < outputs; ++j) bias[j] += b[j];
    }
    return {weights: scaled, bias};
  }

  // ---- shaders ----------------------------------------------------------------------------
  const VERTEX = `#version 300 es
uniform vec4 u_quad;    // Model-pixel rectangle x0, y0, x1, y1 drawn from this tile.
uniform vec4 u_uvmap;   // Texture coordinate = model pixel * xy + zw.
uniform vec3 u_view;    // Screen pixel = model pixel * z + xy (device pixels, y down).
uniform vec2 u_canvas;  // Canvas size in device pixels.
out vec2 v_uv;
void main() {
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  vec2 p = mix(u_quad.xy, u_quad.zw, corner);
  v_uv = p * u_uvmap.xy + u_uvmap.zw;
  vec2 s = p * u_view.z + u_view.xy;
  gl_Position = vec4(2.0 * s.x / u_canvas.x - 1.0, 1.0 - 2.0 * s.y / u_canvas.y, 0.0, 1.0);
}
`;

  const MODE_CODES = {'default': 0, 'normals': 1, 'diffuse-gain': 2, 'specular': 3};

  function lit(v) {  // A float literal for GLSL.
    if (!Number.isFinite(v)) throw new Error('non-finite constant in model.json');
    const s = Number(v).toPrecision(9);
    return /[.eE]/.test(s) ? s : s + '.0';
  }

  // The value of plane p as a GLSL expression of its texel t<p> (and of its low byte's).
  function planeValue(model, p) {
    const plane = model.planes[p];
    if (plane.low !== undefined)  // 16 bits: (high * 256 + low) / 65535 of the range.
      return `((t${p} * 65280.0 + t${plane.low} * 255.0) * ${lit(plane.scale / 65535)} + ${lit(plane.bias)})`;
    return `(t${p} * ${lit(plane.scale)} + ${lit(plane.bias)})`;
  }

  // The images a mode reads: the derived modes add the normal's (and their low bytes').
  function imagesFor(model, mode) {
    const normal = new Set();
    for (const p of model.derived.normal_planes) {
      normal.add(p);
      if (model.planes[p].low !== undefined) normal.add(model.planes[p].low);
    }
    const out = [];
    model.images.forEach((image, i) => {
      if (mode !== 'default' || !image.planes.every((p) => normal.has(p))) out.push(i);
    });
    return out;
  }

  function transferCode(transfer) {
    if (transfer === 'none') return 'return v;';
    if (transfer === 'srgb') return 'return mix(12.92 * v, 1.055 * pow(v, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, v));';
    const m = /^gamma ([0-9.]+)$/.exec(transfer);
    if (m && Number(m[1]) > 0) return `return pow(v, vec3(${lit(1 / Number(m[1]))}));`;
    throw new Error('unknown display_transfer "' + transfer + '"');
  }

  // The fragment shader of one mode for this model: planes fetched from the tile's texture
  // array (layer = image, channel = the plane's place in it), then model.h / derived.cpp.
  function fragmentShader(model, mode) {
    const rec = model.reconstruction;
    const outputs = rec.linear.outputs;
    const entries = rec.linear.weights.entries;
    const combine = rec.combine;
    const lines = [];
    const used = new Set(imagesFor(model, mode));
    model.images.forEach((image, layer) => {
      if (!used.has(layer)) return;
      lines.push(`  vec4 i${layer} = texture(u_tiles, vec3(v_uv, ${layer}.0));`);
      image.planes.forEach((p, k) => lines.push(`  float t${p} = i${layer}.${'rgb'[k]};`));
    });
    if (model.coverage_plane !== null && model.coverage_plane !== undefined)
      lines.push(`  if (t${model.coverage_plane} < 0.5) { o_colour = vec4(0.0); return; }`);
    const sums = [];
    for (let j = 0; j < outputs; ++j) sums.push([`u_b[${j}]`]);
    entries.forEach((e, i) => sums[e[1]].push(`t${e[0]} * u_w[${i}]`));
    sums.forEach((terms, j) => lines.push(`  float o${j} = ${terms.join(' + ')};`));
    if (combine === 'direct') {
      lines.push(outputs === 1 ? '  vec3 rgb = vec3(o0);' : '  vec3 rgb = vec3(o0, o1, o2);');
    } else {
      const cp = rec.chroma_planes;
      lines.push(`  vec3 chroma = vec3(${cp.map((p) => planeValue(model, p)).join(', ')});`);
      lines.push(combine === 'plane' ? '  vec3 rgb = Plane(chroma, o0);' : '  vec3 rgb = chroma * o0;');
    }
    const code = MODE_CODES[mode];
    if (code > 0) {
      const np = model.derived.normal_planes;
      lines.push(`  vec3 n = vec3(${np.map((p) => planeValue(model, p)).join(', ')});`);
    }
    if (code === 2) {
      const a = [[], [], [], [], [], []];
      const c = [0, 0, 0, 0, 0, 0];
      for (const [p, i, weight] of model.derived.luminance_ptm.entries) {
        a[i].push(`t${p} * ${lit(weight * model.planes[p].scale)}`);
        c[i] += weight * model.planes[p].bias;
      }
      lines.push(`  float a[6] = float[6](${a.map((t, i) => [lit(c[i])].concat(t).join(' + ')).join(',\n    ')});`);
    }
    const result = ['rgb', '0.5 * (n + 1.0)', 'DiffuseGain(a, n, rgb, chroma)', 'Specular(n, rgb, o0)'][code];
    const chromaDecl = combine === 'direct' ? '  vec3 chroma = vec3(0.0);\n' : '';
    return `#version 300 es
precision highp float;
precision highp sampler2DArray;
#define COMBINE ${{direct: 0, chroma_times_luminance: 1, plane: 2}[combine]}
uniform sampler2DArray u_tiles;
uniform float u_w[${Math.max(1, entries.length)}];
uniform float u_b[${outputs}];
uniform float u_wp[6];
uniform vec3 u_half;
uniform float u_gain, u_kd, u_ks, u_exponent;
in vec2 v_uv;
out vec4 o_colour;
vec3 Plane(vec3 p, float l) { return p + l * (l < 0.0 ? p : vec3(1.0) - p); }
vec3 Transfer(vec3 v) {
  v = clamp(v, 0.0, 1.0);
  ${transferCode(model.display_transfer)}
}
vec3 DiffuseGain(float a[6], vec3 n, vec3 rgb, vec3 chroma) {
  float g = u_gain, nu = n.x, nv = n.y;
  float b[6];
  b[0] = g * a[0];
  b[1] = g * a[1];
  b[2] = g * a[2];
  b[3] = (1.0 - g) * (2.0 * a[0] * nu + a[2] * nv) + a[3];
  b[4] = (1.0 - g) * (2.0 * a[1] * nv + a[2] * nu) + a[4];
  b[5] = (1.0 - g) * (a[0] * nu * nu + a[1] * nv * nv + a[2] * nu * nv) + (a[3] - b[3]) * nu +
         (a[4] - b[4]) * nv + a[5];
  float plain = 0.0, boosted = 0.0;
  for (int k = 0; k < 6; ++k) {
    plain += a[k] * u_wp[k];
    boosted += b[k] * u_wp[k];
  }
#if COMBINE == 1
  return chroma * boosted;
#elif COMBINE == 2
  return Plane(chroma, boosted);
#else
  return rgb * (abs(plain) > 1e-6 ? boosted / plain : 0.0);
#endif
}
vec3 Specular(vec3 n, vec3 rgb, float luminance) {
  float s = u_exponent == 0.0 ? 1.0 : pow(max(0.0, dot(n, u_half)), u_exponent);
#if COMBINE == 1
  float lum = luminance;
#else
  float lum = (rgb.r + rgb.g + rgb.b) / 3.0;
#endif
  return u_kd * rgb + u_ks * s * lum;
}
void main() {
${chromaDecl}${lines.join('\n')}
  o_colour = vec4(Transfer(${result}), 1.0);
}
`;
  }

  function compile(gl, type, source) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS))
      throw new Error('shader: ' + gl.getShaderInfoLog(shader));
    return shader;
  }

  function buildProgram(gl, model, mode) {
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, fragmentShader(model, mode)));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error('program: ' + gl.getProgramInfoLog(program));
    const names = ['u_quad', 'u_uvmap', 'u_view', 'u_canvas', 'u_tiles', 'u_w', 'u_b', 'u_wp', 'u_half', 'u_gain',
      'u_kd', 'u_ks', 'u_exponent'];
    const loc = {};
    for (const n of names) loc[n] = gl.getUniformLocation(program, n);
    return {program, loc};
  }

  // Per-frame uniforms of the light and the mode's parameters.
  function setFrameUniforms(gl, prog, model, state) {
    const l = state.light;
    const u = linearUniforms(model, l);
    gl.uniform1fv(prog.loc.u_w, u.weights.length ? u.weights : new Float32Array(1));
    gl.uniform1fv(prog.loc.u_b, u.bias);
    gl.uniform1fv(prog.loc.u_wp, new Float32Array(basisWeights('ptm', l)));
    const h = [l[0], l[1], l[2] + 1], hn = Math.hypot(h[0], h[1], h[2]) || 1;
    gl.uniform3f(prog.loc.u_half, h[0] / hn, h[1] / hn, h[2] / hn);
    gl.uniform1f(prog.loc.u_gain, state.gain);
    gl.uniform1f(prog.loc.u_kd, state.kd);
    gl.uniform1f(prog.loc.u_ks, state.ks);
    gl.uniform1f(prog.loc.u_exponent, state.exponent);
  }

  // Fills layers of a tile's texture array (one RGBA8 layer per image of the model, made on
  // the first call) from ImageBitmaps: bitmaps[i] goes to layer layers[i].
  function fillTileTexture(gl, tile, layerCount, layers, bitmaps) {
    const w = bitmaps[0].width, h = bitmaps[0].height;
    if (!tile.texture) {
      tile.texture = gl.createTexture();
      tile.width = w, tile.height = h;
      gl.bindTexture(gl.TEXTURE_2D_ARRAY, tile.texture);
      gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, gl.RGBA8, w, h, layerCount);
      for (const [k, v] of [[gl.TEXTURE_MIN_FILTER, gl.LINEAR], [gl.TEXTURE_MAG_FILTER, gl.LINEAR],
        [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]])
        gl.texParameteri(gl.TEXTURE_2D_ARRAY, k, v);
    }
    gl.bindTexture(gl.TEXTURE_2D_ARRAY, tile.texture);
    gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
    bitmaps.forEach((b, i) => {
      if (b.width !== tile.width || b.height !== tile.height) throw new Error('tile images of different sizes');
      gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, layers[i], w, h, 1, gl.RGBA, gl.UNSIGNED_BYTE, b);
    });
  }

  // Checks model.json before anything is built from it; returns a list of problems.
  function checkModel(model) {
    const problems = [];
    if (!model || model.format !== 'ptmkit-compact') problems.push('model.json is not a ptmkit-compact file');
    else if (!(model.format_version >= 1 && model.format_version <= 1))
      problems.push('model.json has format_version ' + model.format_version + '; this viewer reads version 1');
    else {
      const fn = model.reconstruction && model.reconstruction.linear && model.reconstruction.linear.weights;
      if (!fn || !weightFunctions[fn.function])
        problems.push('model.json needs weight function "' + (fn && fn.function) + '", which this viewer lacks');
      if (!model.tiles || model.tiles.layout !== 'dzi') problems.push('model.json has no Deep Zoom tiles');
    }
    return problems;
  }

  ptmkit.gl = {basisWeights, weightFunctions, linearUniforms, fragmentShader, buildProgram, setFrameUniforms,
    fillTileTexture, imagesFor, checkModel, MODE_CODES};
  ptmkit.weightFunctions = weightFunctions;
})(window);
