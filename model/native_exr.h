// The native model's OpenEXR layout (docs/formats.md, "Native model"), shared by the in-memory
// writer (WriteNativeModel, model/model_io.cpp) and the streaming one (ExrSink, model/exr_sink.h).
#pragma once

#include <ImfFrameBuffer.h>
#include <ImfHeader.h>

#include <string>

#include "model/model.h"

namespace ptm::internal {

// Size, attributes and channels of a model of this shape (coefficients not looked at);
// uncompressed scanlines in increasing order.
Imf::Header NativeModelHeader(const Model& shape);
// Slices for rows [row0, row0 + rows): `coeffs`, `chroma` (null for rgb) and `coverage` (null
// without) hold those rows only, in Model layout.
Imf::FrameBuffer NativeModelRows(const Model& shape, const float* coeffs, const float* chroma,
                                 const float* coverage, int row0, int rows);
// The channel of coefficient `term` of plane `plane` ("coeff.P.TT").
std::string NativeCoeffChannel(int plane, int term);
// Gives OpenEXR's line-block thread pool all cores (once).
void UseAllCores();

}  // namespace ptm::internal
