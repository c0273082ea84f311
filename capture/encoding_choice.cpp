#include "capture/encoding_choice.h"

#include <cmath>

#include "capture/base/error.h"
#include "capture/codecs/encoding_tags.h"
#include "capture/codecs/image_io.h"

namespace ptm {
namespace {
constexpr double kGammaAgreement = 0.01;

// What the files' tags say, all of them: empty when none says anything; InputError naming two
// files whose tags disagree.
std::optional<Encoding> TagsOf(const std::vector<std::filesystem::path>& images, std::string* first_tagged) {
  std::optional<Encoding> found;
  for (const std::filesystem::path& path : images) {
    const EncodingTag tag = ReadEncodingTag(path);
    if (!tag.encoding) continue;
    if (!found) {
      found = tag.encoding, *first_tagged = path.string();
    } else if (!SameTransferWithin(*found, *tag.encoding)) {
      throw InputError(path.string(), "its tags say " + tag.encoding->Name() + " (" + tag.evidence + ") but " +
                                          *first_tagged + "'s say " + found->Name() +
                                          ": one capture has one encoding (--encoding to state it)");
    }
  }
  return found;
}

LambertianTest RunTest(const EncodingInputs& in) {
  if (!in.coarse.empty()) return RunLambertianTest(in.coarse, in.lights, in.valid);
  std::vector<cv::Mat> coarse;
  for (const std::filesystem::path& path : in.images) coarse.push_back(CoarseGrey(ReadImage(path), kLambertianTestPx));
  return RunLambertianTest(coarse, in.lights, in.valid);
}

std::string Disagrees(const LambertianTest& test, const Encoding& taken, const std::string& whose) {
  return "the " + test.Report() + " disagrees with " + whose + " (" + taken.Name() + ")";
}
}  // namespace

bool SameTransferWithin(const Encoding& a, const Encoding& b) {
  if (a.transfer != b.transfer) return false;
  return a.transfer != Transfer::kGamma || std::abs(a.gamma - b.gamma) <= kGammaAgreement;
}

EncodingChoice ChooseCaptureEncoding(const EncodingInputs& in) {
  EncodingChoice choice;
  std::string tagged_file;
  const std::optional<Encoding> tags = TagsOf(in.images, &tagged_file);
  const bool can_test = in.run_test && !in.lights.empty() && in.lights.size() == in.images.size();
  auto test = [&]() -> const LambertianTest* {
    if (!can_test) return nullptr;
    if (!choice.test) choice.test = RunTest(in);
    return choice.test->conclusive ? &*choice.test : nullptr;
  };
  if (in.forced) {
    choice.encoding = *in.forced;
    if (choice.encoding.source.empty()) choice.encoding.source = "stated (--encoding)";
    if (tags && !SameTransferWithin(*tags, *in.forced))
      choice.warnings.push_back("--encoding " + in.forced->Name() + " overrides the files' tags (" +
                                tags->source + ", " + tagged_file + ")");
    else if (const LambertianTest* t = test(); t && !SameTransferWithin(t->verdict, *in.forced))
      choice.warnings.push_back(Disagrees(*t, *in.forced, "--encoding"));
    return choice;
  }
  if (tags) {
    if (in.stated && !SameTransferWithin(*in.stated, *tags))
      throw InputError(tagged_file, "the manifest says the capture is " + in.stated->Name() + " (" +
                                        in.stated->source + ") but the file's tags say " + tags->Name() + " (" +
                                        tags->source + "): --encoding " + in.stated->Name() + " to force it");
    choice.encoding = *tags;
    if (const LambertianTest* t = test(); t && !SameTransferWithin(t->verdict, *tags))
      choice.warnings.push_back(Disagrees(*t, *tags, "the files' tags"));
    return choice;
  }
  if (in.stated) {
    choice.encoding = *in.stated;
    if (const LambertianTest* t = test(); t && !SameTransferWithin(t->verdict, *in.stated))
      choice.warnings.push_back(Disagrees(*t, *in.stated, "the manifest"));
    return choice;
  }
  if (const LambertianTest* t = test()) {
    choice.encoding = t->verdict;
    choice.encoding.source = "the files say nothing; " + t->Report();
    return choice;
  }
  const std::string why = can_test ? "the files say nothing and the " + choice.test->Report()
                          : in.lights.empty() ? std::string("the files say nothing and no lights to test them with")
                                              : std::string("the files say nothing");
  choice.encoding = in.depth == CV_32F ? Encoding::Linear("assumed (float images hold light): " + why)
                                       : Encoding::Srgb("assumed (what cameras write): " + why);
  return choice;
}

}  // namespace ptm
