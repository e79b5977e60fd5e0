#pragma once
// Shared by the viewer's tests: the page's folder beside the programs, and a plain HTTP GET on
// loopback over a real socket.

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

namespace mocap::view {

// A page folder of the test's own: an index, a script, and a file beside the folder that the
// server must not serve.
inline std::string PageDir() {
  const std::string dir = testing::TempDir() + "/view_page_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir + "/three");
  std::ofstream(dir + "/index.html") << "<!doctype html><title>mocap</title>";
  std::ofstream(dir + "/viewer.js") << "export const x = 1;";
  std::ofstream(dir + "/../secret.txt") << "not for the page";
  return dir;
}

// One HTTP/1.1 GET over a plain socket: the status line's code and the body.
inline std::pair<int, std::string> Get(int port, const std::string& path) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return {-1, ""};
  }
  const std::string request =
      "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  (void)!write(fd, request.data(), request.size());
  std::string response;
  char buffer[4096];
  for (ssize_t n; (n = read(fd, buffer, sizeof buffer)) > 0;)
    response.append(buffer, static_cast<size_t>(n));
  close(fd);
  const size_t body = response.find("\r\n\r\n");
  if (response.size() < 12 || body == std::string::npos) return {-1, response};
  return {std::stoi(response.substr(9, 3)), response.substr(body + 4)};
}

}  // namespace mocap::view
