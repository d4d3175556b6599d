// Two processes in two network namespaces (ip netns + a veth pair, shared
// memory off) discover each other and exchange the command over the veth
// link. Skips, saying why, where namespaces cannot be made (no root or
// CAP_NET_ADMIN). All addresses live inside the namespaces this test makes.
#include <unistd.h>

#include <cstdlib>

#include "dds_test_util.hpp"

using namespace mppi_test;

namespace {

int sh(const std::string& cmd) {
  const int st = std::system((cmd + " >/dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

struct Namespaces {
  std::string a, b, va, vb, why;
  bool ok = false;
  Namespaces() {
    const std::string id = std::to_string(getpid() % 100000);
    a = "mppi_a" + id;
    b = "mppi_b" + id;
    va = "mva" + id;
    vb = "mvb" + id;
    if (sh("ip netns add " + a) != 0) {
      why = "cannot create a network namespace (needs root or CAP_NET_ADMIN, and iproute2)";
      return;
    }
    if (sh("ip netns add " + b) != 0 || sh("ip link add " + va + " type veth peer name " + vb) != 0 ||
        sh("ip link set " + va + " netns " + a) != 0 || sh("ip link set " + vb + " netns " + b) != 0 ||
        sh("ip -n " + a + " addr add 10.213.7.1/24 dev " + va) != 0 ||
        sh("ip -n " + b + " addr add 10.213.7.2/24 dev " + vb) != 0 || sh("ip -n " + a + " link set " + va + " up") != 0 ||
        sh("ip -n " + b + " link set " + vb + " up") != 0 || sh("ip -n " + a + " link set lo up") != 0 ||
        sh("ip -n " + b + " link set lo up") != 0) {
      why = "cannot set up the veth pair between the namespaces (veth module missing?)";
      return;
    }
    ok = true;
  }
  ~Namespaces() {
    sh("ip netns del " + a);
    sh("ip netns del " + b);
  }
  long rx_packets(const std::string& ns, const std::string& dev) {
    Child c("ip netns exec " + ns + " cat /sys/class/net/" + dev + "/statistics/rx_packets");
    if (c.wait() != 0) return -1;
    return std::atol(c.output().c_str());
  }
};

}  // namespace

TEST(DdsNetns, CommandCrossesTheVethLink) {
  Namespaces ns;
  if (!ns.ok) GTEST_SKIP() << "skipped: " << ns.why;
  const long rx0 = ns.rx_packets(ns.a, ns.va);
  const std::string domain = "71";
  Child echo("exec ip netns exec " + ns.a + " " MPPI_DDS_PROBE " echo " + domain + " 10.213.7.1 10.213.7.2 6");
  Child command("exec ip netns exec " + ns.b + " " MPPI_DDS_PROBE " command " + domain + " 10.213.7.2 10.213.7.1 6");
  ASSERT_TRUE(echo.started() && command.started());
  EXPECT_EQ(command.wait(), 0) << "command side:\n" << command.output() << "\necho side:\n" << echo.output();
  EXPECT_TRUE(command.output_contains("command echoed")) << command.output();
  EXPECT_EQ(echo.wait(), 0) << echo.output();
  EXPECT_TRUE(echo.output_contains("echo 555.0")) << echo.output();
  // The data went over the veth link (shared memory is off in both processes).
  EXPECT_GT(ns.rx_packets(ns.a, ns.va), rx0 + 5);
}
