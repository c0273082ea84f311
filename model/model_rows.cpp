#include "model/model_rows.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfInputFile.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

#include "capture/base/error.h"
#include "capture/codecs/image_io.h"
#include "model/model_io.h"
#include "model/native_exr.h"

namespace ptm {
namespace fs = std::filesystem;
namespace {

// `band` shaped as `shape` with `rows` rows, its vectors sized for them.
void ShapeBand(const Model& shape, int rows, Model* band) {
  FloatBuffer coeffs = std::move(band->coeffs), chroma = std::move(band->chroma),
              coverage = std::move(band->coverage);
  *band = shape;
  band->height = rows;
  band->coeffs = std::move(coeffs);
  band->chroma = std::move(chroma);
  band->coverage = std::move(coverage);
  band->coeffs.resize(band->Pixels() * band->FloatsPerPixel());
  band->chroma.resize(shape.factoring == Factoring::kRgb ? 0 : band->Pixels() * 3);
  band->coverage.resize(shape.has_coverage ? band->Pixels() : 0);
}

class MemoryRows : public ModelRows {
 public:
  explicit MemoryRows(const Model& model) : model_(model) {
    shape_ = model;
    shape_.coeffs = {}, shape_.chroma = {}, shape_.coverage = {};
  }
  const Model& Shape() const override { return shape_; }
  void Read(int row0, int rows, int step, Model* band) override {
    ShapeBand(shape_, rows, band);
    const size_t w = model_.width, floats = model_.FloatsPerPixel();
    for (int r = 0; r < rows; ++r) {
      const size_t from = static_cast<size_t>(row0 + r * step) * w, to = r * w;
      std::memcpy(band->coeffs.data() + to * floats, model_.coeffs.data() + from * floats,
                  w * floats * sizeof(float));
      if (!band->chroma.empty())
        std::memcpy(band->chroma.data() + to * 3, model_.chroma.data() + from * 3,
                    w * 3 * sizeof(float));
      if (!band->coverage.empty())
        std::memcpy(band->coverage.data() + to, model_.coverage.data() + from, w * sizeof(float));
    }
  }

 private:
  const Model& model_;
  Model shape_;
};

class OwnedRows : public MemoryRows {
 public:
  explicit OwnedRows(std::unique_ptr<Model> model) : MemoryRows(*model), owned_(std::move(model)) {}

 private:
  std::unique_ptr<Model> owned_;
};

// A native model's rows straight from OpenEXR into the band.
class ExrRows : public ModelRows {
 public:
  explicit ExrRows(const fs::path& path) : path_(path.string()) {
    shape_ = ReadNativeModelShape(path);
    internal::UseAllCores();
    try {
      file_ = std::make_unique<Imf::InputFile>(path.c_str());
    } catch (const std::exception& e) {
      throw InputError(path_, std::string("cannot read native model: ") + e.what());
    }
    const Imf::ChannelList& channels = file_->header().channels();
    for (int p = 0; p < shape_.CoeffPlanes(); ++p)
      for (int k = 0; k < shape_.Terms(); ++k)
        if (!channels.findChannel(internal::NativeCoeffChannel(p, k)))
          throw InputError(path_, "model lacks the channel " + internal::NativeCoeffChannel(p, k));
    if (shape_.factoring != Factoring::kRgb)
      for (const char* name : {"chroma.R", "chroma.G", "chroma.B"})
        if (!channels.findChannel(name))
          throw InputError(path_, std::string("model lacks the channel ") + name);
    PlanRawRows();
  }
  const Model& Shape() const override { return shape_; }
  void Read(int row0, int rows, int step, Model* band) override {
    ShapeBand(shape_, rows, band);
    try {
      if (!raw_.empty()) {
        for (int r = 0; r < rows; ++r) ReadRawRow(row0 + r * step, *band, r);
      } else if (step == 1) {
        ReadRows(row0, rows, *band, 0);
      } else {
        for (int r = 0; r < rows; ++r) ReadRows(row0 + r * step, 1, *band, r);
      }
    } catch (const std::exception& e) {
      throw InputError(path_, std::string("cannot read native model: ") + e.what());
    }
    if (!raw_.empty()) return;  // (Raw rows are checked as they are copied.)
    // Non-finite coefficients would poison every render; a damaged file is rejected.
    for (float v : band->coeffs)
      if (!std::isfinite(v)) throw InputError(path_, "model holds non-finite coefficients");
    for (float v : band->chroma)
      if (!std::isfinite(v)) throw InputError(path_, "model holds non-finite chroma");
    for (float v : band->coverage)
      if (!(v >= 0 && v <= 1)) throw InputError(path_, "model holds a coverage outside 0..1");
  }

 private:
  // File rows [row0, row0 + rows) into the band's rows from `at`.
  void ReadRows(int row0, int rows, Model& band, int at) {
    const Imath::Box2i dw = file_->header().dataWindow();
    // Slice::Make anchors each slice at the rows' window (no out-of-range pointer arithmetic).
    const Imath::Box2i window(Imath::V2i(dw.min.x, dw.min.y + row0),
                              Imath::V2i(dw.max.x, dw.min.y + row0 + rows - 1));
    const size_t w = band.width, floats = band.FloatsPerPixel(), pixel0 = at * w;
    const size_t xs = floats * sizeof(float);
    Imf::FrameBuffer fb;
    char* base = reinterpret_cast<char*>(band.coeffs.data() + pixel0 * floats);
    for (int p = 0; p < band.CoeffPlanes(); ++p)
      for (int k = 0; k < band.Terms(); ++k)
        fb.insert(internal::NativeCoeffChannel(p, k),
                  Imf::Slice::Make(Imf::FLOAT, base + (p * band.Terms() + k) * sizeof(float),
                                   window, xs, xs * w));
    if (!band.chroma.empty()) {
      char* cbase = reinterpret_cast<char*>(band.chroma.data() + pixel0 * 3);
      const char* names[3] = {"chroma.R", "chroma.G", "chroma.B"};
      for (int c = 0; c < 3; ++c)
        fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, cbase + c * sizeof(float), window,
                                             3 * sizeof(float), 3 * sizeof(float) * w));
    }
    if (!band.coverage.empty())
      fb.insert("coverage",
                Imf::Slice::Make(Imf::FLOAT, reinterpret_cast<char*>(band.coverage.data() + pixel0),
                                 window, sizeof(float), sizeof(float) * w));
    file_->setFrameBuffer(fb);
    file_->readPixels(window.min.y, window.max.y);
  }

  // Where each of the file's channels goes (in the file's order) when its rows can be read
  // raw: an uncompressed file of 32-bit float channels on a little-endian machine, as ptm fit
  // writes them. OpenEXR's own copy assembles each float from its bytes (Xdr), a third of a
  // 24 MP publish's CPU time; raw rows are plain floats, channel after channel.
  struct RawChannel {
    int kind = -1;  // 0 coefficient, 1 chroma, 2 coverage, -1 not read.
    int index = 0;  // Its place in the pixel's coefficients or chroma.
  };
  void PlanRawRows() {
    const Imf::Header& h = file_->header();
    if (std::endian::native != std::endian::little || h.compression() != Imf::NO_COMPRESSION)
      return;
    std::vector<RawChannel> plan;
    for (auto c = h.channels().begin(); c != h.channels().end(); ++c) {
      if (c.channel().type != Imf::FLOAT || c.channel().xSampling != 1 ||
          c.channel().ySampling != 1)
        return;
      RawChannel raw;
      const std::string name = c.name();
      for (int p = 0; p < shape_.CoeffPlanes(); ++p)
        for (int k = 0; k < shape_.Terms(); ++k)
          if (name == internal::NativeCoeffChannel(p, k)) raw = {0, p * shape_.Terms() + k};
      for (int k = 0; k < 3 && shape_.factoring != Factoring::kRgb; ++k)
        if (name == std::string("chroma.") + "RGB"[k]) raw = {1, k};
      if (name == "coverage" && shape_.has_coverage) raw = {2, 0};
      plan.push_back(raw);
    }
    row_bytes_ = static_cast<int>(plan.size() * shape_.width * sizeof(float));
    row_.resize(plan.size() * shape_.width);
    raw_ = std::move(plan);
  }
  // File row `row` (from the data window's top) into the band's row `at`.
  void ReadRawRow(int row, Model& band, int at) {
    int size = row_bytes_;
    file_->rawPixelDataToBuffer(file_->header().dataWindow().min.y + row,
                                reinterpret_cast<char*>(row_.data()), size);
    if (size != row_bytes_)
      throw InputError(path_, "row " + std::to_string(row) + " holds " + std::to_string(size) +
                                  " bytes, not " + std::to_string(row_bytes_));
    const size_t w = band.width, floats = band.FloatsPerPixel();
    for (size_t i = 0; i < raw_.size(); ++i) {
      float* dst = nullptr;
      size_t stride = 1;
      if (raw_[i].kind == 0)
        dst = band.coeffs.data() + at * w * floats + raw_[i].index, stride = floats;
      else if (raw_[i].kind == 1)
        dst = band.chroma.data() + at * w * 3 + raw_[i].index, stride = 3;
      else if (raw_[i].kind == 2)
        dst = band.coverage.data() + at * w;
      if (!dst) continue;
      const float* values = row_.data() + i * w;
      bool finite = true;
      for (size_t x = 0; x < w; ++x)
        finite &= raw_[i].kind == 2 ? values[x] >= 0 && values[x] <= 1 : std::isfinite(values[x]);
      if (!finite)
        throw InputError(path_, raw_[i].kind == 0   ? "model holds non-finite coefficients"
                                : raw_[i].kind == 1 ? "model holds non-finite chroma"
                                                    : "model holds a coverage outside 0..1");
      for (size_t x = 0; x < w; ++x) dst[x * stride] = values[x];
    }
  }

  std::string path_;
  Model shape_;
  std::unique_ptr<Imf::InputFile> file_;
  std::vector<RawChannel> raw_;  // Empty: rows through OpenEXR's frame buffers.
  int row_bytes_ = 0;
  std::vector<float> row_;  // One raw row, channel after channel.
};

}  // namespace

std::unique_ptr<ModelRows> OpenModelRows(const fs::path& path) {
  ReadModelShape(path);  // Existence, extension and header checked first.
  if (LowerExtension(path) == ".exr") return std::make_unique<ExrRows>(path);
  return std::make_unique<OwnedRows>(std::make_unique<Model>(ReadModel(path)));
}

std::unique_ptr<ModelRows> ModelRowsOf(const Model& model) {
  return std::make_unique<MemoryRows>(model);
}

}  // namespace ptm
