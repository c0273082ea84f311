// A model read band by band, so that a command which looks at each pixel once (ptm publish)
// never holds the whole float model: a native .exr's rows come straight from the file into a
// band's buffers (reused from band to band); a .ptm or .rti, whose readers decode whole
// files, or a model already in memory, is copied out a band at a time.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "model/model.h"

namespace ptm {

class ModelRows {
 public:
  virtual ~ModelRows() = default;
  // The model's size and kind, coefficient vectors empty.
  virtual const Model& Shape() const = 0;
  // Rows row0, row0 + step, ..., `rows` of them (all inside the model), into `band`: the
  // shape with height `rows`, its vectors resized (a vector's memory is reused once it is
  // large enough). Throws InputError naming the file for a read failure and, as ReadModel,
  // for non-finite coefficients or chroma and a coverage outside 0..1 in those rows.
  virtual void Read(int row0, int rows, int step, Model* band) = 0;
};

// Rows of `path` (.exr streamed; .ptm and .rti read whole first). Throws as ReadModelShape.
std::unique_ptr<ModelRows> OpenModelRows(const std::filesystem::path& path);
// Rows of a model in memory, which must outlive the reader.
std::unique_ptr<ModelRows> ModelRowsOf(const Model& model);

}  // namespace ptm
