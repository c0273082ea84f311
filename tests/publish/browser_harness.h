// A real browser for the publish tests and benchmark, from Debian packages alone: a static
// file server on 127.0.0.1 (counting what it serves), a minimal HTTP/1.1 client, and a
// WebDriver session through chromedriver driving headless Chromium (SwiftShader WebGL2).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <thread>

namespace ptm::test {

// Serves the files under `root` on 127.0.0.1 (a free port) until destroyed: GET and HEAD only,
// one thread per connection, no listing.
class StaticServer {
 public:
  explicit StaticServer(std::filesystem::path root);
  ~StaticServer();
  int port() const { return port_; }
  std::string Url(const std::string& path = "") const;
  uint64_t bytes_served() const { return bytes_.load(); }
  long requests() const { return requests_.load(); }
  void ResetCounts() { bytes_ = 0, requests_ = 0; }

 private:
  void Serve(int client);
  std::filesystem::path root_;
  int listener_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> bytes_{0};
  std::atomic<long> requests_{0};
  std::atomic<int> active_{0};
  std::thread thread_;
};

struct HttpResponse {
  int status = 0;
  std::string body;
};
// One request to 127.0.0.1:port; throws std::runtime_error when the connection fails.
HttpResponse HttpRequest(int port, const std::string& method, const std::string& path,
                         const std::string& body = "", int timeout_s = 120);

// Paths of Debian's chromium and chromedriver, or empty when either is missing.
std::string ChromiumPath();
std::string ChromedriverPath();

// One headless Chromium through chromedriver (started on a free port, stopped on destruction).
class Browser {
 public:
  // `extra_args` are added to the headless flags this machine needs (docs/rendering.md).
  Browser(int width, int height, const std::vector<std::string>& extra_args = {});
  ~Browser();
  void Navigate(const std::string& url);
  // Runs `script` (a function body; `arguments[0]` is the callback for the async form) and
  // returns its value. Throws std::runtime_error with the browser's message on an error.
  nlohmann::json Execute(const std::string& script);
  nlohmann::json ExecuteAsync(const std::string& script);
  // A PNG screenshot of the element matching `css`, decoded (BGR or BGRA as the PNG is).
  cv::Mat ElementScreenshot(const std::string& css);
  cv::Mat Screenshot();

 private:
  nlohmann::json Command(const std::string& method, const std::string& path,
                         const nlohmann::json& body);
  int driver_pid_ = -1;
  int port_ = 0;
  std::string session_;
  std::filesystem::path profile_;
};

}  // namespace ptm::test
