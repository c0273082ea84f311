// Where a fit's coefficients go. The fitter finishes the model band by band (rows top first)
// and hands each band to a sink: a Model in memory (ModelSink), or a writer that stores only
// what its file needs (PtmSink, model/ptm_sink.h), so a 2048x2048 fit to a .ptm never holds the
// 300 MB float model.
#pragma once

#include <atomic>
#include <mutex>
#include <string>

#include "capture/base/error.h"
#include "model/model.h"

namespace ptm {

class FitSink {
 public:
  virtual ~FitSink() = default;
  // Once, before the first band: the model's shape (size, basis, factoring, channels,
  // value_max, linear_light), with empty coefficient and chroma vectors.
  virtual void Begin(const Model& shape) = 0;
  // Where rows [row0, row0 + rows) go, in Model layout (rows * width * FloatsPerPixel()
  // coefficients; rows * width * 3 chroma for factored models, else null). Valid until Commit.
  virtual float* Coeffs(int row0, int rows) = 0;
  virtual float* Chroma(int row0, int rows) = 0;
  // Where the rows' coverage goes (rows * width) when the shape has_coverage; null when the
  // sink's file has no place for it (a .ptm or .rti: an empty pixel is written as zero
  // coefficients, docs/formats.md).
  virtual float* Coverage(int, int) { return nullptr; }
  // Row r (0-based within the band) of the band at row0 is final. Called once per row, from
  // worker threads, rows of one band in any order, all before the band's Commit.
  virtual void CommitRow(int row0, int r) = 0;
  // The band's values are final. Bands come in order, from one thread.
  virtual void Commit(int row0, int rows) = 0;
};

// For sinks that write each band to a file once it is final: counts a band's committed rows
// so that whichever worker commits the last one writes the band (usually while the other
// still decodes the next band), and keeps a failed write's message for Commit, which runs on
// the fitter's thread.
class BandWrites {
 public:
  void Reset() { error_.clear(); }                         // At Begin.
  void StartBand(int rows) { rows_ = rows, done_ = 0; }     // When a band's buffers are handed out.
  // From CommitRow, once per row: runs write() after the band's last row.
  template <typename Write>
  void RowCommitted(Write write) {
    if (done_.fetch_add(1) + 1 != rows_) return;
    try {
      write();
    } catch (const InputError& e) {
      std::lock_guard lock(mutex_);
      error_ = e.what();
    }
  }
  void Check() const {  // From Commit: throws the failed write's InputError.
    if (!error_.empty()) throw InputError(error_);
  }

 private:
  int rows_ = 0;
  std::atomic<int> done_{0};
  std::mutex mutex_;
  std::string error_;
};

// Fills a Model in place: Coeffs and Chroma point into it, so nothing is copied.
class ModelSink : public FitSink {
 public:
  explicit ModelSink(Model* model) : model_(model) {}
  void Begin(const Model& shape) override {
    *model_ = shape;
    model_->Allocate();
  }
  float* Coeffs(int row0, int) override { return model_->CoeffsAt(row0, 0); }
  float* Chroma(int row0, int) override {
    return model_->chroma.empty() ? nullptr : model_->chroma.data() + static_cast<size_t>(row0) * model_->width * 3;
  }
  float* Coverage(int row0, int) override {
    return model_->coverage.empty()
               ? nullptr
               : model_->coverage.data() + static_cast<size_t>(row0) * model_->width;
  }
  void CommitRow(int, int) override {}
  void Commit(int, int) override {}

 private:
  Model* model_;
};

}  // namespace ptm
