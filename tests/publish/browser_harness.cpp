#include "tests/publish/browser_harness.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <stdexcept>

namespace ptm::test {
namespace fs = std::filesystem;
namespace {

int Listen(int* port) {
  int s = ::socket(AF_INET, SOCK_STREAM, 0);
  int one = 1;
  ::setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  if (::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0 || ::listen(s, 64) != 0) {
    ::close(s);
    throw std::runtime_error("cannot listen on 127.0.0.1");
  }
  socklen_t len = sizeof(addr);
  ::getsockname(s, reinterpret_cast<sockaddr*>(&addr), &len);
  *port = ntohs(addr.sin_port);
  return s;
}

int FreePort() {
  int port = 0;
  ::close(Listen(&port));
  return port;
}

bool SendAll(int fd, const std::string& data) {
  size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<size_t>(n);
  }
  return true;
}

std::string ContentType(const fs::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json") return "application/json";
  if (ext == ".jpg") return "image/jpeg";
  if (ext == ".png") return "image/png";
  if (ext == ".dzi") return "application/xml";
  return "text/plain; charset=utf-8";
}

std::string DecodeChunked(const std::string& body) {
  std::string out;
  size_t at = 0;
  while (at < body.size()) {
    const size_t eol = body.find("\r\n", at);
    if (eol == std::string::npos) break;
    const size_t size = std::stoul(body.substr(at, eol - at), nullptr, 16);
    if (size == 0) break;
    out += body.substr(eol + 2, size);
    at = eol + 2 + size + 2;
  }
  return out;
}

const char kElementKey[] = "element-6066-11e4-a52e-4f735466cecf";

std::string Base64Decode(const std::string& in) {
  static const std::string chars =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  int value = 0, bits = -8;
  for (char c : in) {
    const size_t d = chars.find(c);
    if (d == std::string::npos) continue;
    value = (value << 6) + static_cast<int>(d), bits += 6;
    if (bits >= 0) out.push_back(static_cast<char>((value >> bits) & 0xff)), bits -= 8;
  }
  return out;
}

}  // namespace

// ---- StaticServer ----------------------------------------------------------------------------
StaticServer::StaticServer(fs::path root) : root_(std::move(root)) {
  listener_ = Listen(&port_);
  thread_ = std::thread([this] {
    while (!stop_) {
      pollfd p{listener_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      const int client = ::accept(listener_, nullptr, nullptr);
      if (client < 0) continue;
      ++active_;
      std::thread([this, client] {
        Serve(client);
        ::close(client);
        --active_;
      }).detach();
    }
  });
}

StaticServer::~StaticServer() {
  stop_ = true;
  thread_.join();
  ::close(listener_);
  while (active_ > 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

std::string StaticServer::Url(const std::string& path) const {
  return "http://127.0.0.1:" + std::to_string(port_) + "/" + path;
}

void StaticServer::Serve(int client) {
  timeval timeout{10, 0};
  ::setsockopt(client, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  std::string request;
  char buffer[4096];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 65536) {
    const ssize_t n = ::recv(client, buffer, sizeof(buffer), 0);
    if (n <= 0) return;
    request.append(buffer, static_cast<size_t>(n));
  }
  std::istringstream line(request.substr(0, request.find("\r\n")));
  std::string method, target;
  line >> method >> target;
  std::string path = target.substr(0, target.find_first_of("?#"));
  if (path.empty() || path.back() == '/') path += "index.html";
  ++requests_;
  const fs::path file = root_ / path.substr(1);
  std::string body, status = "200 OK";
  std::ifstream in(file, std::ios::binary);
  if (path.find("..") != std::string::npos || (method != "GET" && method != "HEAD") ||
      !fs::is_regular_file(file) || !in) {
    status = "404 Not Found", body = "not found\n";
  } else {
    body.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string head = "HTTP/1.1 " + status + "\r\nContent-Type: " + ContentType(file) +
                           "\r\nContent-Length: " + std::to_string(body.size()) +
                           "\r\nConnection: close\r\n\r\n";
  if (SendAll(client, head) && method == "GET" && SendAll(client, body)) bytes_ += body.size();
}

// ---- HTTP client -----------------------------------------------------------------------------
HttpResponse HttpRequest(int port, const std::string& method, const std::string& path,
                         const std::string& body, int timeout_s) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (::connect(s, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    ::close(s);
    throw std::runtime_error("cannot connect to 127.0.0.1:" + std::to_string(port));
  }
  timeval timeout{timeout_s, 0};
  ::setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  const std::string request =
      method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
      "\r\nContent-Type: application/json; charset=utf-8\r\nContent-Length: " +
      std::to_string(body.size()) + "\r\nConnection: close\r\n\r\n" + body;
  SendAll(s, request);
  // Read until the body is complete (Content-Length, or the last chunk): servers such as
  // chromedriver may keep the connection open whatever the request asked.
  std::string response, headers;
  size_t split = std::string::npos, length = std::string::npos;
  bool chunked = false;
  char buffer[65536];
  for (ssize_t n; (n = ::recv(s, buffer, sizeof(buffer), 0)) > 0;) {
    response.append(buffer, static_cast<size_t>(n));
    if (split == std::string::npos && (split = response.find("\r\n\r\n")) != std::string::npos) {
      headers = response.substr(0, split);
      for (char& c : headers) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      chunked = headers.find("transfer-encoding: chunked") != std::string::npos;
      const size_t at = headers.find("content-length:");
      if (at != std::string::npos) length = std::stoul(headers.substr(at + 15));
    }
    if (split == std::string::npos) continue;
    if (length != std::string::npos && response.size() >= split + 4 + length) break;
    if (chunked && response.size() >= 5 &&
        response.compare(response.size() - 5, 5, "0\r\n\r\n") == 0)
      break;
  }
  ::close(s);
  if (split == std::string::npos)
    throw std::runtime_error("no HTTP response from port " + std::to_string(port));
  HttpResponse out;
  out.status = std::atoi(response.c_str() + response.find(' ') + 1);
  out.body = response.substr(split + 4, length);
  if (chunked) out.body = DecodeChunked(out.body);
  return out;
}

// ---- Browser ---------------------------------------------------------------------------------
std::string ChromiumPath() { return fs::exists("/usr/bin/chromium") ? "/usr/bin/chromium" : ""; }
std::string ChromedriverPath() {
  return fs::exists("/usr/bin/chromedriver") ? "/usr/bin/chromedriver" : "";
}

Browser::Browser(int width, int height, const std::vector<std::string>& extra_args) {
  port_ = FreePort();
  std::random_device random;
  profile_ = fs::temp_directory_path() /
             ("ptmkit-chromium-" + std::to_string(::getpid()) + "-" + std::to_string(random()));
  fs::create_directories(profile_);
  const std::string log = (profile_ / "chromedriver.log").string();
  driver_pid_ = ::fork();
  if (driver_pid_ == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1), ::dup2(fd, 2);
    const std::string port_arg = "--port=" + std::to_string(port_);
    const std::string driver = ChromedriverPath();
    ::execl(driver.c_str(), driver.c_str(), port_arg.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  for (;;) {
    try {
      if (HttpRequest(port_, "GET", "/status", "", 5).status == 200) break;
    } catch (const std::runtime_error&) {
    }
    if (std::chrono::steady_clock::now() > deadline)
      throw std::runtime_error("chromedriver did not start");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // As root, on a machine without a GPU or a network: docs/rendering.md, "Publishing".
  std::vector<std::string> args = {
      "--headless=new",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
      "--disable-dev-shm-usage",
      "--force-device-scale-factor=1",
      "--force-color-profile=srgb",
      "--hide-scrollbars",
      "--user-data-dir=" + (profile_ / "profile").string(),
      "--window-size=" + std::to_string(width) + "," + std::to_string(height)};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  const nlohmann::json caps = {
      {"capabilities",
       {{"alwaysMatch",
         {{"browserName", "chrome"},
          {"goog:chromeOptions", {{"binary", ChromiumPath()}, {"args", args}}}}}}}};
  const nlohmann::json value = Command("POST", "/session", caps);
  session_ = value.at("sessionId").get<std::string>();
  Command("POST", "/session/" + session_ + "/timeouts", {{"script", 120000}, {"pageLoad", 120000}});
}

Browser::~Browser() {
  try {
    if (!session_.empty()) Command("DELETE", "/session/" + session_, nullptr);
  } catch (const std::exception&) {
  }
  if (driver_pid_ > 0) {
    ::kill(driver_pid_, SIGTERM);
    ::waitpid(driver_pid_, nullptr, 0);
  }
  std::error_code ec;
  fs::remove_all(profile_, ec);
}

nlohmann::json Browser::Command(const std::string& method, const std::string& path,
                                const nlohmann::json& body) {
  const HttpResponse r = HttpRequest(port_, method, path, body.is_null() ? "" : body.dump());
  nlohmann::json reply = nlohmann::json::parse(r.body, nullptr, false);
  if (reply.is_discarded())
    throw std::runtime_error("chromedriver: not JSON: " + r.body.substr(0, 200));
  const nlohmann::json value = reply.value("value", nlohmann::json());
  if (r.status != 200) {
    const std::string message = value.is_object() ? value.value("message", r.body) : r.body;
    throw std::runtime_error("chromedriver " + path + ": " + message.substr(0, 2000));
  }
  return value;
}

void Browser::Navigate(const std::string& url) {
  Command("POST", "/session/" + session_ + "/url", {{"url", url}});
}

nlohmann::json Browser::Execute(const std::string& script) {
  return Command("POST", "/session/" + session_ + "/execute/sync",
                 {{"script", script}, {"args", nlohmann::json::array()}});
}

nlohmann::json Browser::ExecuteAsync(const std::string& script) {
  return Command("POST", "/session/" + session_ + "/execute/async",
                 {{"script", script}, {"args", nlohmann::json::array()}});
}

cv::Mat Browser::ElementScreenshot(const std::string& css) {
  const nlohmann::json element = Command("POST", "/session/" + session_ + "/element",
                                         {{"using", "css selector"}, {"value", css}});
  const std::string id = element.at(kElementKey).get<std::string>();
  const std::string png = Base64Decode(
      Command("GET", "/session/" + session_ + "/element/" + id + "/screenshot", nullptr)
          .get<std::string>());
  return cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_COLOR);
}

cv::Mat Browser::Screenshot() {
  const std::string png = Base64Decode(
      Command("GET", "/session/" + session_ + "/screenshot", nullptr).get<std::string>());
  return cv::imdecode(std::vector<uchar>(png.begin(), png.end()), cv::IMREAD_COLOR);
}

}  // namespace ptm::test
