// SPDX-License-Identifier: BSD-3-Clause
// The svfc process's own error paths, which need no CAN: bad configuration, plant keys, incomplete options and
// a missing interface end with a clear message and their documented exit codes (2 usage, 4 bus), before the
// process touches a bus or a file.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <utility>

namespace {

struct ProcessResult {
  int code;
  std::string output;
};

ProcessResult run_svfc(const std::string& args) {
  const std::string emulator = SVFC_EMULATOR;
  const std::string cmd = (emulator.empty() ? "" : emulator + " ") + SVFC_BIN_PATH + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ProcessResult r{-1, {}};
  if (p == nullptr) return r;
  char buf[512];
  while (fgets(buf, sizeof buf, p) != nullptr) r.output += buf;
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

TEST(SvfcCli, BadConfigurationNamesTheKeyAndExits2) {
  const ProcessResult r = run_svfc("--set trigger.a_et=1.5");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("key 'trigger.a_et'"), std::string::npos) << r.output;
}

TEST(SvfcCli, PlantAndSimulatorKeysAreNotTheFirmwaresAndExit2) {
  // The firmware owns only the controller, vehicle-model, node and reference keys (docs/model.md); the plant's,
  // the actuators' and the disturbance's belong to svsim and must be refused, not silently ignored.
  for (const char* set : {"plant.dt_s=1", "actuator.model=servo", "disturbance.profile=none"}) {
    const ProcessResult r = run_svfc(std::string("--set ") + set);
    EXPECT_EQ(r.code, 2) << set << ": " << r.output;
    const std::string key = std::string(set).substr(0, std::string(set).find('='));
    EXPECT_NE(r.output.find("key '" + key + "': not a firmware key"), std::string::npos) << r.output;
  }
  const ProcessResult list = run_svfc("--list-keys");
  EXPECT_EQ(list.code, 0) << list.output;
  EXPECT_NE(list.output.find("trigger.a_et = "), std::string::npos) << list.output;
  EXPECT_EQ(list.output.find("\nplant."), std::string::npos) << list.output;
  EXPECT_EQ(list.output.find("\nactuator."), std::string::npos) << list.output;
}

TEST(SvfcCli, IncompleteOrOutOfRangeOptionsExit2) {
  // Each refusal names what is wrong: {arguments, a part of the message}.
  const std::pair<const char*, const char*> kCases[] = {
      {"--mode lockstep", "--mode lockstep needs --sync-fd"},
      {"--mode realtime --auth-key /nonexistent/key", "--auth-key needs --auth-epoch"},
      {"--mode realtime --auth-epoch /nonexistent/epoch", "--auth-epoch needs --auth-key"},
      {"--mode realtime --auth-key /nonexistent/key --auth-epoch /nonexistent/e", "svfc: --auth-key: "},
      {"--keepalive-ms -1", "--keepalive-ms"},
      {"--mode realtime --spin", "--spin: only in --mode lockstep"},
      {"--no-such-option", "--no-such-option"},
      // The bus cannot carry a first-order hold's slope: refused before anything runs.
      {"--mode realtime --set allocation.mode=constrained --set trigger.space=effect --set trigger.hold=first",
       "key 'trigger.hold': first needs a slope"},
      {"--mode realtime --set trigger.min_interval_s=11", "trigger.min_interval_s"},
  };
  for (const auto& [args, message] : kCases) {
    const ProcessResult r = run_svfc(args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << ": " << r.output;
  }
  // The key file's refusal names the file.
  EXPECT_NE(run_svfc("--mode realtime --auth-key /nonexistent/key --auth-epoch /nonexistent/e")
                .output.find("/nonexistent/key"),
            std::string::npos);
}

TEST(SvfcCli, AnEpochFileThatCannotBeAdvancedExits2) {
  // A good key (the FIPS-197 test key as 32 hex digits, mode 0600) with an epoch file in a missing folder: the
  // epoch cannot be advanced, so the node must not start (a reused epoch would reuse freshness values).
  const std::string key = ::testing::TempDir() + "svfc_cli_key.hex";
  std::remove(key.c_str());
  const int fd = ::open(key.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  ASSERT_GE(fd, 0);
  const char hex[] = "2b7e151628aed2a6abf7158809cf4f3c\n";
  ASSERT_EQ(::write(fd, hex, sizeof hex - 1), static_cast<ssize_t>(sizeof hex - 1));
  ::close(fd);
  const ProcessResult r = run_svfc("--mode realtime --auth-key " + key + " --auth-epoch /nonexistent/dir/svfc.epoch");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("svfc: --auth-epoch: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/dir/svfc.epoch"), std::string::npos) << r.output;
  std::remove(key.c_str());
}

TEST(SvfcCli, MissingInterfaceIsAClearErrorAndExits4) {
  const ProcessResult r = run_svfc("--can nosuchcan7 --mode realtime --steps 1");
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("cannot open CAN interface 'nosuchcan7'"), std::string::npos) << r.output;
}

}  // namespace
