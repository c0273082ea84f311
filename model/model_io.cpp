#include "model/model_io.h"

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <thread>

#include "capture/base/atomic_file.h"
#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "model/compact_model.h"
#include "model/native_exr.h"
#include "model/rti_format.h"

namespace ptm {
namespace fs = std::filesystem;

namespace {
constexpr const char* kModelFormat = "ptmkit-model";
constexpr long kMaxModelPixels = 1l << 28;  // 16384 x 16384; bounds every allocation.
const char* kChromaNames[3] = {"chroma.R", "chroma.G", "chroma.B"};
// Each pixel's coverage (Model::coverage), present only in models that record it.
constexpr const char* kCoverageName = "coverage";

std::string CoeffChannel(int plane, int term) {
  char name[32];
  std::snprintf(name, sizeof(name), "coeff.%d.%02d", plane, term);
  return name;
}

template <typename A>
const A* Attribute(const Imf::Header& h, const char* name, const std::string& src) {
  const A* a = h.findTypedAttribute<A>(name);
  if (!a) throw InputError(src, std::string("native model lacks the attribute '") + name + "'");
  return a;
}

// A learned kind's tables (model/learned.h) as attributes ptmkit.learned.*: rbf's sigma, or
// bilinear's grid.
void InsertLearned(const LearnedTables& t, Imf::Header* h) {
  h->insert("ptmkit.learned.planes", Imf::IntAttribute(t.planes));
  h->insert("ptmkit.learned.kernel", Imf::StringAttribute(LearnedKernel(t.kind)));
  h->insert("ptmkit.learned.trend", Imf::StringAttribute(LearnedTrend(t.kind)));
  if (t.kind == "bilinear")
    h->insert("ptmkit.learned.grid", Imf::IntAttribute(t.grid));
  else
    h->insert("ptmkit.learned.sigma", Imf::DoubleAttribute(t.sigma));
  h->insert("ptmkit.learned.ridge", Imf::DoubleAttribute(t.ridge));
  h->insert("ptmkit.learned.hull_limit_rad", Imf::DoubleAttribute(t.hull_limit_rad));
  std::vector<float> lights;
  for (const Eigen::Vector3d& l : t.lights)
    for (int j = 0; j < 3; ++j) lights.push_back(static_cast<float>(l[j]));
  h->insert("ptmkit.learned.lights", Imf::FloatVectorAttribute(lights));
  h->insert("ptmkit.learned.interp", Imf::FloatVectorAttribute(t.interp));
  h->insert("ptmkit.learned.mean", Imf::FloatVectorAttribute(t.mean));
  h->insert("ptmkit.learned.basis", Imf::FloatVectorAttribute(t.basis));
  h->insert("ptmkit.learned.luminance_ptm", Imf::FloatVectorAttribute(t.luminance_ptm));
}

std::shared_ptr<const LearnedTables> ReadLearned(const Imf::Header& h, const std::string& kind, const std::string& src) {
  auto t = std::make_shared<LearnedTables>();
  t->kind = kind;
  t->planes = Attribute<Imf::IntAttribute>(h, "ptmkit.learned.planes", src)->value();
  if (Attribute<Imf::StringAttribute>(h, "ptmkit.learned.kernel", src)->value() != LearnedKernel(kind) ||
      Attribute<Imf::StringAttribute>(h, "ptmkit.learned.trend", src)->value() != LearnedTrend(kind))
    throw InputError(src, "learned model tables: unknown kernel or trend for the kind " + kind);
  if (kind == "bilinear") {
    t->sigma = 0;
    t->grid = Attribute<Imf::IntAttribute>(h, "ptmkit.learned.grid", src)->value();
  } else {
    t->sigma = Attribute<Imf::DoubleAttribute>(h, "ptmkit.learned.sigma", src)->value();
  }
  t->ridge = Attribute<Imf::DoubleAttribute>(h, "ptmkit.learned.ridge", src)->value();
  t->hull_limit_rad = Attribute<Imf::DoubleAttribute>(h, "ptmkit.learned.hull_limit_rad", src)->value();
  const std::vector<float>& lights = Attribute<Imf::FloatVectorAttribute>(h, "ptmkit.learned.lights", src)->value();
  if (lights.size() % 3 != 0) throw InputError(src, "learned model tables: light list is not of 3-vectors");
  for (size_t i = 0; i + 2 < lights.size(); i += 3) {
    const Eigen::Vector3d l(lights[i], lights[i + 1], lights[i + 2]);
    t->lights.push_back(l.allFinite() && std::abs(l.norm() - 1) < 1e-3 ? l.normalized() : l);
  }
  t->interp = Attribute<Imf::FloatVectorAttribute>(h, "ptmkit.learned.interp", src)->value();
  t->mean = Attribute<Imf::FloatVectorAttribute>(h, "ptmkit.learned.mean", src)->value();
  t->basis = Attribute<Imf::FloatVectorAttribute>(h, "ptmkit.learned.basis", src)->value();
  t->luminance_ptm = Attribute<Imf::FloatVectorAttribute>(h, "ptmkit.learned.luminance_ptm", src)->value();
  t->Validate(src);
  t->Prepare();
  return t;
}
}  // namespace

namespace internal {
// OpenEXR compresses and decompresses line blocks on a thread pool; the default is none.
void UseAllCores() {
  static const bool once = [] {
    Imf::setGlobalThreadCount(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
    return true;
  }();
  (void)once;
}
}  // namespace internal
using internal::UseAllCores;

namespace internal {

Imf::Header NativeModelHeader(const Model& shape) {
  Imf::Header header(shape.width, shape.height);
  // Uncompressed: ZIP saves only 10% on float coefficients (their low mantissa bits are
  // noise) and took 5.5-6 s of a 2048x2048 HSH-9 fit's 7 s (any zlib level); readers take
  // any OpenEXR compression. Scanlines in increasing order, so a writer can stream them.
  header.compression() = Imf::NO_COMPRESSION;
  header.lineOrder() = Imf::INCREASING_Y;
  header.insert("ptmkit.format", Imf::StringAttribute(kModelFormat));
  header.insert("ptmkit.format_version", Imf::IntAttribute(kModelFormatVersion));
  header.insert("ptmkit.basis", Imf::StringAttribute(shape.KindName()));
  if (shape.learned) InsertLearned(*shape.learned, &header);
  header.insert("ptmkit.factoring", Imf::StringAttribute(FactoringName(shape.factoring)));
  header.insert("ptmkit.channels", Imf::IntAttribute(shape.channels));
  header.insert("ptmkit.value_max", Imf::DoubleAttribute(shape.value_max));
  header.insert("ptmkit.linear_light", Imf::IntAttribute(shape.linear_light ? 1 : 0));
  header.insert("ptmkit.encoding", Imf::StringAttribute(shape.encoding.Name()));
  header.insert("ptmkit.encoding_source", Imf::StringAttribute(shape.encoding.source));
  header.insert("ptmkit.light_frame", Imf::StringAttribute(shape.light_frame));
  for (int p = 0; p < shape.CoeffPlanes(); ++p)
    for (int k = 0; k < shape.Terms(); ++k) header.channels().insert(CoeffChannel(p, k), Imf::Channel(Imf::FLOAT));
  if (shape.factoring != Factoring::kRgb)
    for (int c = 0; c < 3; ++c) header.channels().insert(kChromaNames[c], Imf::Channel(Imf::FLOAT));
  if (shape.has_coverage) header.channels().insert(kCoverageName, Imf::Channel(Imf::FLOAT));
  return header;
}

std::string NativeCoeffChannel(int plane, int term) { return CoeffChannel(plane, term); }

Imf::FrameBuffer NativeModelRows(const Model& shape, const float* coeffs, const float* chroma,
                                 const float* coverage, int row0, int rows) {
  // Slice::Make anchors the slices at the rows' window without out-of-range pointer arithmetic.
  const Imath::Box2i window(Imath::V2i(0, row0), Imath::V2i(shape.width - 1, row0 + rows - 1));
  Imf::FrameBuffer fb;
  const size_t per_pixel = shape.FloatsPerPixel();
  const size_t xs = per_pixel * sizeof(float), ys = xs * shape.width;
  const char* base = reinterpret_cast<const char*>(coeffs);
  for (int p = 0; p < shape.CoeffPlanes(); ++p)
    for (int k = 0; k < shape.Terms(); ++k)
      fb.insert(CoeffChannel(p, k),
                Imf::Slice::Make(Imf::FLOAT, base + (p * shape.Terms() + k) * sizeof(float), window, xs, ys));
  if (shape.factoring != Factoring::kRgb) {
    const char* cbase = reinterpret_cast<const char*>(chroma);
    const size_t cx = 3 * sizeof(float), cy = cx * shape.width;
    for (int c = 0; c < 3; ++c)
      fb.insert(kChromaNames[c], Imf::Slice::Make(Imf::FLOAT, cbase + c * sizeof(float), window, cx, cy));
  }
  if (shape.has_coverage)
    fb.insert(kCoverageName, Imf::Slice::Make(Imf::FLOAT, reinterpret_cast<const char*>(coverage),
                                              window, sizeof(float), sizeof(float) * shape.width));
  return fb;
}

}  // namespace internal

void WriteNativeModel(const fs::path& path, const Model& model) {
  UseAllCores();
  model.Validate(path.string());
  AtomicFile file(path);
  try {
    Imf::OutputFile out(file.temp_path().c_str(), internal::NativeModelHeader(model));
    out.setFrameBuffer(internal::NativeModelRows(model, model.coeffs.data(), model.chroma.data(),
                                                 model.coverage.data(), 0, model.height));
    out.writePixels(model.height);
  } catch (const std::exception& e) {
    throw InputError(path.string(), std::string("cannot write native model: ") + e.what());
  }
  file.Commit();
}

namespace {
// The model's shape from a native file's header: attributes and size checked, no coefficients.
Model NativeShape(const Imf::Header& h, const fs::path& path) {
  const std::string src = path.string();
  Model model;
  const Imf::StringAttribute* format = h.findTypedAttribute<Imf::StringAttribute>("ptmkit.format");
  if (!format || format->value() != kModelFormat)
    throw InputError(src, "an OpenEXR file but not a ptmkit model (no ptmkit.format attribute)");
  const int version = Attribute<Imf::IntAttribute>(h, "ptmkit.format_version", src)->value();
  if (version < 1 || version > kModelFormatVersion)
    throw InputError(src, "model format_version " + std::to_string(version) +
                              " is not supported (this ptm reads 1.." + std::to_string(kModelFormatVersion) + ")");
  const std::string kind = Attribute<Imf::StringAttribute>(h, "ptmkit.basis", src)->value();
  if (IsLearnedKind(kind))
    model.learned = ReadLearned(h, kind, src);
  else if (!ParseBasis(kind, &model.basis))
    throw InputError(src, "unknown basis '" + EscapeForMessage(kind) + "' in the model attributes");
  if (!ParseFactoring(Attribute<Imf::StringAttribute>(h, "ptmkit.factoring", src)->value(), &model.factoring))
    throw InputError(src, "unknown factoring in the model attributes");
  model.channels = Attribute<Imf::IntAttribute>(h, "ptmkit.channels", src)->value();
  model.value_max = Attribute<Imf::DoubleAttribute>(h, "ptmkit.value_max", src)->value();
  model.linear_light = Attribute<Imf::IntAttribute>(h, "ptmkit.linear_light", src)->value() != 0;
  // Models written before the encoding was recorded re-encoded linear light as sRGB.
  model.encoding = Encoding::Srgb("assumed: the model was written before its encoding was recorded");
  if (const auto* e = h.findTypedAttribute<Imf::StringAttribute>("ptmkit.encoding")) {
    if (!ParseEncoding(e->value(), &model.encoding))
      throw InputError(src, "unknown ptmkit.encoding '" + EscapeForMessage(e->value()) + "'");
    const auto* why = h.findTypedAttribute<Imf::StringAttribute>("ptmkit.encoding_source");
    model.encoding.source = why ? why->value() : "stated";
  }
  model.light_frame = Attribute<Imf::StringAttribute>(h, "ptmkit.light_frame", src)->value();
  model.has_coverage = h.channels().findChannel(kCoverageName) != nullptr;
  const Imath::Box2i dw = h.dataWindow();
  const long w = static_cast<long>(dw.max.x) - dw.min.x + 1, ht = static_cast<long>(dw.max.y) - dw.min.y + 1;
  if (w <= 0 || ht <= 0 || w * ht > kMaxModelPixels)
    throw InputError(src, "model size " + std::to_string(w) + "x" + std::to_string(ht) + " is out of range");
  if ((model.channels != 1 && model.channels != 3) || !(model.value_max > 0) || !std::isfinite(model.value_max))
    throw InputError(src, "model attributes out of range (channels, value_max)");
  model.width = static_cast<int>(w);
  model.height = static_cast<int>(ht);
  if (model.factoring != Factoring::kRgb && model.channels != 3)
    throw InputError(src, "a factored model must have 3 channels");
  if (model.learned && (model.factoring != Factoring::kRgb || model.channels != 3))
    throw InputError(src, "a learned model must be rgb with 3 channels");
  const double floats = static_cast<double>(model.Pixels()) *
                        (model.FloatsPerPixel() + (model.factoring == Factoring::kRgb ? 0 : 3));
  if (floats * sizeof(float) > kMaxExrExpansion * static_cast<double>(fs::file_size(path)))
    throw InputError(src, "model size " + std::to_string(w) + "x" + std::to_string(ht) +
                              " needs more data than the file can hold (truncated or damaged)");
  return model;
}
}  // namespace

Model ReadNativeModelShape(const fs::path& path) {
  try {
    Imf::InputFile file(path.c_str());
    return NativeShape(file.header(), path);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path.string(), std::string("cannot read native model: ") + e.what());
  }
}

Model ReadNativeModel(const fs::path& path) {
  UseAllCores();
  const std::string src = path.string();
  Model model;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& h = file.header();
    model = NativeShape(h, path);
    const Imath::Box2i dw = h.dataWindow();
    // (Checked before the model, whose memory is committed at once, is allocated.)
    model.Allocate();
    Imf::FrameBuffer fb;
    const size_t per_pixel = model.FloatsPerPixel();
    const size_t xs = per_pixel * sizeof(float), ys = xs * model.width;
    // Slices are anchored at the data window's corner by Slice::Make: subtracting the window's
    // origin from the buffer pointer here would be pointer overflow (UB) for a window that does
    // not start at (0, 0) (what UBSan reports in the row reader's EXR path under fuzz_image).
    char* base = reinterpret_cast<char*>(model.coeffs.data());
    for (int p = 0; p < model.CoeffPlanes(); ++p)
      for (int k = 0; k < model.Terms(); ++k) {
        const std::string name = CoeffChannel(p, k);
        if (!h.channels().findChannel(name)) throw InputError(src, "model lacks the channel " + name);
        fb.insert(name, Imf::Slice::Make(Imf::FLOAT, base + (p * model.Terms() + k) * sizeof(float),
                                         dw, xs, ys));
      }
    if (!model.chroma.empty()) {
      const size_t cx = 3 * sizeof(float), cy = cx * model.width;
      char* cbase = reinterpret_cast<char*>(model.chroma.data());
      for (int c = 0; c < 3; ++c) {
        if (!h.channels().findChannel(kChromaNames[c]))
          throw InputError(src, std::string("model lacks the channel ") + kChromaNames[c]);
        fb.insert(kChromaNames[c],
                  Imf::Slice::Make(Imf::FLOAT, cbase + c * sizeof(float), dw, cx, cy));
      }
    }
    if (model.has_coverage)
      fb.insert(kCoverageName,
                Imf::Slice::Make(Imf::FLOAT, reinterpret_cast<char*>(model.coverage.data()), dw,
                                 sizeof(float), sizeof(float) * model.width));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(src, std::string("cannot read native model: ") + e.what());
  }
  // Non-finite coefficients would poison every render; a damaged file is rejected whole.
  for (float v : model.coeffs)
    if (!std::isfinite(v)) throw InputError(src, "model holds non-finite coefficients");
  for (float v : model.chroma)
    if (!std::isfinite(v)) throw InputError(src, "model holds non-finite chroma");
  for (float v : model.coverage)
    if (!(v >= 0 && v <= 1)) throw InputError(src, "model holds a coverage outside 0..1");
  return model;
}

Model ReadModelShape(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path.string(), "model file not found");
  const std::string ext = LowerExtension(path);
  if (ext == ".exr") return ReadNativeModelShape(path);
  if (ext == ".ptm") return ReadPtmShape(path);
  if (ext == ".rti") return ReadRtiShape(path);
  if (ext == ".json") return ReadCompactModelShape(path);
  throw InputError(path.string(), "unknown model extension (expected .exr, .ptm, .rti or a compact .json)");
}

uint64_t ModelReadBytes(const Model& shape, const fs::path& path) {
  const uint64_t floats =
      shape.Pixels() * (shape.FloatsPerPixel() + (shape.factoring == Factoring::kRgb ? 0 : 3) +
                        (shape.has_coverage ? 1 : 0));
  std::error_code ec;
  const std::string ext = LowerExtension(path);
  // The .ptm and .rti readers hold the file's bytes (or decoded JPEG planes, as large) while
  // they fill the floats; OpenEXR reads into the floats directly; the compact reader holds one
  // image's file and its decoded pixels (3 bytes per pixel) at a time.
  if (ext == ".json") return floats * sizeof(float) + 2 * shape.Pixels() * 3;
  const uint64_t file = ext == ".exr" ? 0 : fs::file_size(path, ec);
  return floats * sizeof(float) + (ec ? 0 : file);
}

Model ReadModel(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path.string(), "model file not found");
  const std::string ext = LowerExtension(path);
  if (ext == ".exr") return ReadNativeModel(path);
  if (ext == ".ptm") return ReadPtm(path);
  if (ext == ".rti") return ReadRti(path);
  if (ext == ".json") return ReadCompactModel(path);
  throw InputError(path.string(), "unknown model extension (expected .exr, .ptm, .rti or a compact .json)");
}

void WriteModel(const fs::path& path, const Model& model, const ModelWriteOptions& options) {
  const std::string ext = LowerExtension(path);
  if (ext == ".exr") return WriteNativeModel(path, model);
  if (ext == ".json") {
    if (!model.Learned())
      throw UsageError(path.string() + ": the compact .json form holds the learned kinds only; a " +
                       model.KindName() + " model goes to .exr, .ptm or .rti (or `ptm publish`)");
    WriteCompactModel(path, model, options.compact);
    return;
  }
  if (model.Learned())
    throw UsageError(path.string() + ": a learned model (" + model.KindName() +
                     ") is stored natively (.exr) or in the compact form (.json); .ptm and .rti hold the PTM and HSH bases");
  if (ext == ".ptm") return WritePtm(path, model, options.ptm_format);
  if (ext == ".rti") return WriteRti(path, model);
  throw UsageError(path.string() + ": unknown model extension (use .exr, .ptm, .rti or .json)");
}

}  // namespace ptm
