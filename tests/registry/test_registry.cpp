// Registry: discovery, listing, shadowing and every plugin failure, with real
// libraries built by this test's CMakeLists (see libs/).
#include <dlfcn.h>
#include <link.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mppi/cost.hpp"
#include "mppi/map_source.hpp"
#include "mppi/registry.hpp"
#include "mppi/sampler.hpp"
#include "mppi/transport.hpp"
#include "common/registry_options.hpp"

namespace {

const std::string kPlugins = MPPI_REG_TEST_PLUGINS;

std::string dir(const std::string& name) { return kPlugins + "/" + name; }

using mppi_test::only_paths;

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

bool one_line(const std::string& s) { return !s.empty() && s.find('\n') == std::string::npos; }

const mppi::PluginInfo* entry(const mppi::Registry& r, const std::string& name, int level) {
  for (const auto& p : r.plugins())
    if (p.name == name && p.level == level) return &p;
  return nullptr;
}

/// Is a library whose path ends with `suffix` mapped into this process?
bool library_loaded(const std::string& suffix) {
  struct Ctx { const std::string* suffix; bool found; } ctx{&suffix, false};
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) {
        auto* c = static_cast<Ctx*>(data);
        const std::string name = info->dlpi_name ? info->dlpi_name : "";
        if (name.size() >= c->suffix->size() &&
            name.compare(name.size() - c->suffix->size(), c->suffix->size(), *c->suffix) == 0)
          c->found = true;
        return 0;
      },
      &ctx);
  return ctx.found;
}

float first_cost(const mppi::Cost& cost) {
  float x[4] = {0, 0, 0, 0}, u[1] = {0}, out[1] = {-1};
  mppi::BatchView<const float> xv{x, 1, 4, 1, 1};
  mppi::BatchView<const float> uv{u, 1, 1, 1, 1};
  cost.running_cost(xv, uv, out, 1);
  return out[0];
}

TEST(Registry, ListsEveryPluginOfALibraryWithItsManifest) {
  mppi::Registry r(only_paths({dir("good")}));
  EXPECT_TRUE(r.problems().empty()) << r.problems().front();
  ASSERT_EQ(r.plugins().size(), 2u);
  const mppi::PluginInfo* c = r.find("reg_good_cost");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->kind, mppi::PluginKind::kCost);
  EXPECT_EQ(c->version, "1.2.3");
  EXPECT_EQ(c->description, "constant cost for registry tests");
  EXPECT_EQ(c->factory, "mppi_factory_reg_good_cost");
  EXPECT_EQ(c->abi_version, mppi::kAbiVersion);
  EXPECT_EQ(c->eigen_max_align, static_cast<std::uint32_t>(EIGEN_MAX_ALIGN_BYTES));
  EXPECT_TRUE(contains(c->library, "good/libtest_reg_good.so")) << c->library;
  EXPECT_FALSE(c->compiler.empty());
  EXPECT_EQ(c->level, 0);
  EXPECT_FALSE(c->shadowed);
  const mppi::PluginInfo* s = r.find("reg_good_sampler");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->kind, mppi::PluginKind::kSampler);
  EXPECT_EQ(s->library, c->library);
  EXPECT_EQ(r.find("nope"), nullptr);
}

TEST(Registry, CreatesObjectsOfTheRightKind) {
  mppi::Registry r(only_paths({dir("good")}));
  std::string err;
  auto cost = r.create_as<mppi::Cost>("reg_good_cost", mppi::PluginKind::kCost, &err);
  ASSERT_NE(cost, nullptr) << err;
  EXPECT_EQ(first_cost(*cost), 3.f);
  auto sampler = r.create_as<mppi::Sampler>("reg_good_sampler", mppi::PluginKind::kSampler, &err);
  ASSERT_NE(sampler, nullptr) << err;
  EXPECT_EQ(sampler->covariance().size(), 1u);
  // Each create makes a new object.
  auto cost2 = r.create("reg_good_cost", mppi::PluginKind::kCost, &err);
  ASSERT_NE(cost2, nullptr);
  EXPECT_NE(cost2.get(), cost.get());
}

TEST(Registry, LibraryFileGivenDirectly) {
  mppi::Registry r(only_paths({dir("good") + "/libtest_reg_good.so"}));
  EXPECT_NE(r.find("reg_good_cost"), nullptr);
  std::string err;
  EXPECT_NE(r.create("reg_good_sampler", mppi::PluginKind::kSampler, &err), nullptr) << err;
}

TEST(Registry, UnknownNameListsKnownPluginsOfTheKindAndTheNearest) {
  mppi::Registry r(only_paths({dir("good"), dir("lifetime")}));
  std::string err;
  EXPECT_EQ(r.create("reg_good_cots", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "unknown cost plugin 'reg_good_cots'")) << err;
  EXPECT_TRUE(contains(err, "known cost plugins: reg_good_cost, reg_lifetime")) << err;
  EXPECT_TRUE(contains(err, "did you mean 'reg_good_cost'?")) << err;
  EXPECT_FALSE(contains(err, "reg_good_sampler")) << err;
}

TEST(Registry, NearNameOfAnotherKindIsSuggestedWithItsKind) {
  mppi::Registry r(only_paths({dir("good"), dir("lifetime")}));
  std::string err;
  EXPECT_EQ(r.create("reg_good_sampelr", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(contains(err, "unknown cost plugin 'reg_good_sampelr'")) << err;
  EXPECT_TRUE(contains(err, "did you mean 'reg_good_sampler' (a sampler plugin)?")) << err;
  EXPECT_EQ(r.create("zzzzzzzzzz", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_FALSE(contains(err, "did you mean")) << err;
}

TEST(Registry, NotFoundSaysWhereItLooked) {
  mppi::Registry r(only_paths({dir("good"), "/nonexistent/mppi/dir"}));
  std::string err;
  EXPECT_EQ(r.create("foo", mppi::PluginKind::kDynamics, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "dynamics plugin 'foo' not found")) << err;
  EXPECT_TRUE(contains(err, "searched: plugin_paths: " + dir("good") + ", /nonexistent/mppi/dir"))
      << err;
  EXPECT_TRUE(contains(err, "MPPI_PLUGIN_PATH: (none)")) << err;
  // The missing directory is a problem, not a crash.
  ASSERT_EQ(r.problems().size(), 1u);
  EXPECT_TRUE(contains(r.problems()[0], "/nonexistent/mppi/dir: skipped: no such file")) << r.problems()[0];
}

TEST(Registry, WrongKindInARole) {
  mppi::Registry r(only_paths({dir("good")}));
  std::string err;
  EXPECT_EQ(r.create("reg_good_sampler", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "plugin 'reg_good_sampler'")) << err;
  EXPECT_TRUE(contains(err, "libtest_reg_good.so")) << err;
  EXPECT_TRUE(contains(err, "is a sampler plugin, but a cost plugin is needed")) << err;
}

TEST(Registry, FilesThatAreNotPluginsAreSkippedWithAReason) {
  mppi::Registry r(only_paths({dir("junk"), dir("good")}));
  EXPECT_EQ(r.plugins().size(), 2u);  // junk contributes nothing, good still works
  ASSERT_EQ(r.problems().size(), 2u);
  // Sorted: libbroken.so, libtest_reg_plain.so; README.txt is never read.
  EXPECT_TRUE(contains(r.problems()[0], "libbroken.so: skipped: not an ELF file")) << r.problems()[0];
  EXPECT_TRUE(contains(r.problems()[1], "libtest_reg_plain.so: skipped: no .mppi_manifest section"))
      << r.problems()[1];
  for (const auto& p : r.problems()) EXPECT_TRUE(one_line(p)) << p;
  for (const auto& p : r.problems()) EXPECT_FALSE(contains(p, "README")) << p;
}

TEST(Registry, UnresolvedSymbolFailsAtLoadWithTheDlerrorText) {
  mppi::Registry r(only_paths({dir("unresolved")}));
  ASSERT_NE(r.find("reg_unresolved"), nullptr);
  std::string err;
  EXPECT_EQ(r.create("reg_unresolved", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "plugin 'reg_unresolved': cannot load library")) << err;
  EXPECT_TRUE(contains(err, "libtest_reg_unresolved.so")) << err;
  EXPECT_TRUE(contains(err, "undefined symbol: mppi_test_function_that_does_not_exist")) << err;
  EXPECT_FALSE(contains(err, "boost::dll")) << err;
  EXPECT_FALSE(library_loaded("libtest_reg_unresolved.so"));
}

TEST(Registry, AbiMismatchIsRefusedBeforeLoading) {
  mppi::Registry r(only_paths({dir("abi")}));
  const mppi::PluginInfo* info = r.find("reg_abi");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->abi_version, mppi::kAbiVersion + 1);
  ASSERT_EQ(r.problems().size(), 1u);
  EXPECT_TRUE(contains(r.problems()[0], "ABI version")) << r.problems()[0];
  std::string err;
  EXPECT_EQ(r.create("reg_abi", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "plugin 'reg_abi' (library ")) << err;
  EXPECT_TRUE(contains(err, "built for plugin ABI version " + std::to_string(mppi::kAbiVersion + 1) +
                                ", but this mppi core has ABI version " +
                                std::to_string(mppi::kAbiVersion)))
      << err;
  // Its factory calls abort(): we are still here, and it was never mapped.
  EXPECT_FALSE(library_loaded("libtest_reg_abi.so"));
}

TEST(Registry, EigenAlignmentMismatchIsRefusedBeforeLoading) {
  mppi::Registry r(only_paths({dir("eigen")}));
  std::string err;
  EXPECT_EQ(r.create("reg_eigen", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  const int other = EIGEN_MAX_ALIGN_BYTES == 32 ? 16 : 32;
  EXPECT_TRUE(contains(err, "EIGEN_MAX_ALIGN_BYTES=" + std::to_string(other) +
                                ", but this mppi core uses " +
                                std::to_string(EIGEN_MAX_ALIGN_BYTES)))
      << err;
  EXPECT_FALSE(library_loaded("libtest_reg_eigen.so"));
}

TEST(Registry, TwoLibrariesExportingOneNameAtOneLevel) {
  mppi::Registry r(only_paths({dir("dup")}));
  // Both are listed; the second one is marked.
  const auto* a = entry(r, "reg_dup", 0);
  ASSERT_NE(a, nullptr);
  int n = 0;
  for (const auto& p : r.plugins()) n += p.name == "reg_dup";
  EXPECT_EQ(n, 2);
  EXPECT_TRUE(contains(a->duplicate_of, "libtest_reg_dup_b.so")) << a->duplicate_of;
  ASSERT_FALSE(r.problems().empty());
  EXPECT_TRUE(contains(r.problems()[0], "exported twice")) << r.problems()[0];
  std::string err;
  EXPECT_EQ(r.create("reg_dup", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "plugin 'reg_dup' is exported by two libraries at search level "
                            "'plugin_paths'"))
      << err;
  EXPECT_TRUE(contains(err, "libtest_reg_dup_a.so")) << err;
  EXPECT_TRUE(contains(err, "libtest_reg_dup_b.so")) << err;
}

TEST(Registry, SameDirectoryTwiceIsNotADuplicate) {
  mppi::Registry r(only_paths({dir("good"), dir("good") + "/libtest_reg_good.so", dir("good") + "/."}));
  EXPECT_EQ(r.plugins().size(), 2u);
  std::string err;
  EXPECT_NE(r.create("reg_good_cost", mppi::PluginKind::kCost, &err), nullptr) << err;
}

TEST(Registry, HigherLevelShadowsLowerLevel) {
  ::setenv("MPPI_PLUGIN_PATH", (dir("nonexistent_env_dir") + ":" + dir("shadow_low")).c_str(), 1);
  mppi::RegistryOptions o = only_paths({dir("shadow_high")});
  o.use_environment = true;
  mppi::Registry r(o);
  ::unsetenv("MPPI_PLUGIN_PATH");
  ASSERT_EQ(r.search_levels().size(), 4u);
  EXPECT_EQ(r.search_levels()[0].name, "plugin_paths");
  EXPECT_EQ(r.search_levels()[1].name, "MPPI_PLUGIN_PATH");
  ASSERT_EQ(r.search_levels()[1].paths.size(), 2u);
  EXPECT_EQ(r.search_levels()[1].paths[1], dir("shadow_low"));
  const auto* high = entry(r, "reg_shadow", 0);
  const auto* low = entry(r, "reg_shadow", 1);
  ASSERT_NE(high, nullptr);
  ASSERT_NE(low, nullptr);
  EXPECT_FALSE(high->shadowed);
  EXPECT_TRUE(low->shadowed);
  EXPECT_EQ(low->shadowed_by, high->library);
  EXPECT_EQ(r.find("reg_shadow"), high);
  EXPECT_EQ(r.find("reg_shadow")->version, "2.0.0");
  std::string err;
  auto cost = r.create_as<mppi::Cost>("reg_shadow", mppi::PluginKind::kCost, &err);
  ASSERT_NE(cost, nullptr) << err;
  EXPECT_EQ(first_cost(*cost), 2.f);  // the winner's code runs

  // Without the higher level, the lower one is used.
  mppi::Registry low_only(only_paths({dir("shadow_low")}));
  auto low_cost = low_only.create_as<mppi::Cost>("reg_shadow", mppi::PluginKind::kCost, &err);
  ASSERT_NE(low_cost, nullptr) << err;
  EXPECT_EQ(first_cost(*low_cost), 1.f);
}

TEST(Registry, ThrowingConstructor) {
  mppi::Registry r(only_paths({dir("factories")}));
  std::string err;
  EXPECT_EQ(r.create("reg_throws", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "plugin 'reg_throws' (library ")) << err;
  EXPECT_TRUE(contains(err, "constructor threw: constructor says no")) << err;
}

TEST(Registry, FactoryReturningNull) {
  mppi::Registry r(only_paths({dir("factories")}));
  std::string err;
  EXPECT_EQ(r.create("reg_null", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "factory 'mppi_factory_reg_null' returned null")) << err;
}

TEST(Registry, MissingFactorySymbol) {
  mppi::Registry r(only_paths({dir("factories")}));
  std::string err;
  EXPECT_EQ(r.create("reg_nofactory", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "factory symbol 'mppi_factory_reg_nofactory_absent' not found")) << err;
}

TEST(Registry, FactoryOutsideTheLibraryIsRefused) {
  mppi::Registry r(only_paths({dir("factories")}));
  std::string err;
  EXPECT_EQ(r.create("reg_foreign", mppi::PluginKind::kCost, &err), nullptr);  // calling it would abort
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "factory symbol 'abort' is not defined in that library (it resolves to ")) << err;
  EXPECT_TRUE(contains(err, "libc")) << err;
}

// A FIFO on the search path (named, or inside a folder under a library's
// name) is skipped at once: opening it never waits for a writer.
TEST(Registry, FifoOnTheSearchPathIsSkipped) {
  const std::string d = std::string(MPPI_TEST_BINARY_DIR) + "/tests/registry_fifo_" + std::to_string(::getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  const std::string fifo = d + "/libfifo.so";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  mppi::Registry named(only_paths({fifo}));
  ASSERT_EQ(named.problems().size(), 1u);
  EXPECT_TRUE(contains(named.problems()[0], fifo + ": skipped: a FIFO, not a regular file")) << named.problems()[0];
  mppi::Registry folder(only_paths({d}));
  EXPECT_TRUE(folder.plugins().empty());
  std::filesystem::remove_all(d);
}

namespace {
struct WarnLogger : mppi::Logger {
  std::vector<std::string> lines;
  void log(Level level, const std::string& m) override {
    if (level == Level::kWarn) lines.push_back(m);
  }
};
}  // namespace

// A plugin in a world-writable folder loads with a warning (problems() and
// the logger); refuse_writable (MPPI_PLUGIN_REFUSE_WRITABLE=1) skips it.
TEST(Registry, WritablePluginFolderWarnsOrIsRefused) {
  namespace fs = std::filesystem;
  const std::string d = std::string(MPPI_TEST_BINARY_DIR) + "/tests/registry_writable_" + std::to_string(::getpid());
  fs::remove_all(d);
  fs::create_directories(d);
  const std::string lib = d + "/libtest_reg_good.so";
  fs::copy_file(dir("good") + "/libtest_reg_good.so", lib);
  fs::permissions(lib, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                           fs::perms::others_read | fs::perms::others_exec);
  fs::permissions(d, fs::perms::all);  // 0777
  {
    auto o = only_paths({d});
    o.refuse_writable = false;
    WarnLogger log;
    o.logger = &log;
    mppi::Registry r(o);
    EXPECT_FALSE(r.plugins().empty());
    ASSERT_EQ(log.lines.size(), 1u);
    EXPECT_TRUE(contains(log.lines[0], lib + ": warning: its folder " + d + " is world-writable (mode 0777)"))
        << log.lines[0];
    ASSERT_EQ(r.problems().size(), 1u);
    EXPECT_EQ(r.problems()[0], log.lines[0]);
  }
  {
    auto o = only_paths({d});
    o.refuse_writable = true;
    mppi::Registry r(o);
    EXPECT_TRUE(r.plugins().empty());
    ASSERT_EQ(r.problems().size(), 1u);
    EXPECT_TRUE(contains(r.problems()[0], lib + ": skipped: its folder " + d + " is world-writable")) << r.problems()[0];
  }
  // The library itself group-writable, its folder not.
  fs::permissions(d, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                         fs::perms::others_read | fs::perms::others_exec);
  fs::permissions(lib, fs::perms::group_write, fs::perm_options::add);
  {
    auto o = only_paths({d});
    o.refuse_writable = false;
    mppi::Registry r(o);
    ASSERT_EQ(r.problems().size(), 1u);
    EXPECT_TRUE(contains(r.problems()[0], "the plugin library is group-writable")) << r.problems()[0];
  }
  ::setenv("MPPI_PLUGIN_REFUSE_WRITABLE", "1", 1);
  EXPECT_TRUE(mppi::RegistryOptions::default_refuse_writable());
  ::unsetenv("MPPI_PLUGIN_REFUSE_WRITABLE");
  EXPECT_FALSE(mppi::RegistryOptions::default_refuse_writable());
  fs::remove_all(d);
}

TEST(Registry, ObjectWhoseKindContradictsItsManifest) {
  mppi::Registry r(only_paths({dir("factories")}));
  std::string err;
  EXPECT_EQ(r.create("reg_liar", mppi::PluginKind::kCost, &err), nullptr);
  EXPECT_TRUE(one_line(err)) << err;
  EXPECT_TRUE(contains(err, "the manifest says cost but the object is a sampler plugin")) << err;
}

TEST(Registry, LibraryStaysLoadedWhileAnObjectLivesAndIsUnloadedAfter) {
  const std::string lib = "lifetime/libtest_reg_lifetime.so";
  ASSERT_FALSE(library_loaded(lib));
  std::shared_ptr<mppi::Cost> a, b;
  {
    mppi::Registry r(only_paths({dir("lifetime")}));
    EXPECT_FALSE(library_loaded(lib)) << "scanning must not load the library";
    std::string err;
    a = r.create_as<mppi::Cost>("reg_lifetime", mppi::PluginKind::kCost, &err);
    ASSERT_NE(a, nullptr) << err;
    b = r.create_as<mppi::Cost>("reg_lifetime", mppi::PluginKind::kCost, &err);
    ASSERT_NE(b, nullptr) << err;
    EXPECT_TRUE(library_loaded(lib));
  }
  // The registry is gone; the objects keep the library.
  EXPECT_TRUE(library_loaded(lib));
  EXPECT_EQ(first_cost(*a), 7.f);
  a.reset();
  EXPECT_TRUE(library_loaded(lib));
  EXPECT_EQ(first_cost(*b), 7.f);  // the vtable is still mapped
  b.reset();
#if defined(__GNUC__) && !defined(__clang__)
  // Built with -fno-gnu-unique: the last object took the library with it.
  EXPECT_FALSE(library_loaded(lib));
#endif
  // Loading again after unloading works.
  mppi::Registry r2(only_paths({dir("lifetime")}));
  std::string err;
  auto c = r2.create_as<mppi::Cost>("reg_lifetime", mppi::PluginKind::kCost, &err);
  ASSERT_NE(c, nullptr) << err;
  EXPECT_EQ(first_cost(*c), 7.f);
}

TEST(Registry, LibraryWithCudaCodeStaysLoadedAfterItsLastObject) {
  const std::string lib = "lifetime_cuda/libtest_reg_lifetime_cuda.so";
  ASSERT_FALSE(library_loaded(lib));
  {
    mppi::Registry r(only_paths({dir("lifetime_cuda")}));
    std::string err;
    auto a = r.create_as<mppi::Cost>("reg_lifetime", mppi::PluginKind::kCost, &err);
    ASSERT_NE(a, nullptr) << err;
    EXPECT_EQ(first_cost(*a), 7.f);
  }
  // Registry and object gone: the library flagged as holding CUDA code is still mapped
  // (the lifetime library without the flag is unloaded at this point, test above).
  EXPECT_TRUE(library_loaded(lib));
  mppi::Registry r2(only_paths({dir("lifetime_cuda")}));
  std::string err;
  auto c = r2.create_as<mppi::Cost>("reg_lifetime", mppi::PluginKind::kCost, &err);
  ASSERT_NE(c, nullptr) << err;
  EXPECT_EQ(first_cost(*c), 7.f);
}

TEST(Registry, SearchLevelsIncludeBuildTreeAndInstallPrefix) {
  mppi::RegistryOptions o;
  o.use_environment = false;
  mppi::Registry r(o);
  ASSERT_EQ(r.search_levels().size(), 4u);
  EXPECT_EQ(r.search_levels()[2].name, "build tree");
  ASSERT_EQ(r.search_levels()[2].paths.size(), 1u);
  EXPECT_TRUE(contains(r.search_levels()[2].paths[0], "lib/mppi/plugins"));
  EXPECT_EQ(r.search_levels()[3].name, "install prefix");
  ASSERT_EQ(r.search_levels()[3].paths.size(), 1u);
  EXPECT_TRUE(contains(r.search_levels()[3].paths[0], "lib/mppi/plugins"));
  for (const auto& p : r.plugins()) EXPECT_GE(p.level, 2);
}

TEST(Registry, SwitchingTheBuildTreeOffNeverFindsItsPlugins) {
  mppi::RegistryOptions o;
  o.use_environment = false;
  o.use_build_tree = false;
  mppi::Registry r(o);
  EXPECT_TRUE(r.search_levels()[2].paths.empty());
  for (const auto& path : r.search_levels()[3].paths)
    EXPECT_FALSE(contains(path, MPPI_TEST_BINARY_DIR)) << path;
  EXPECT_EQ(r.find("empty") ? r.find("empty")->library.find(MPPI_TEST_BINARY_DIR) : std::string::npos,
            std::string::npos);
}

TEST(Registry, FindsTheProjectsOwnPluginsInTheBuildTree) {
  mppi::RegistryOptions o;
  o.use_environment = false;
  o.use_install_prefix = false;
  mppi::Registry r(o);
  std::string err;
  for (const auto& p : r.plugins()) EXPECT_EQ(p.level, 2) << p.name;
  ASSERT_NE(r.find("empty"), nullptr);
  ASSERT_NE(r.find("model_sim"), nullptr);
  auto map = r.create_as<mppi::MapSource>("empty", mppi::PluginKind::kMapSource, &err);
  EXPECT_NE(map, nullptr) << err;
  auto t = r.create_as<mppi::Transport>("model_sim", mppi::PluginKind::kTransport, &err);
  EXPECT_NE(t, nullptr) << err;
  // Every project plugin in the build tree must be creatable as what it claims to be.
  for (const auto& p : r.plugins()) {
    if (p.shadowed) continue;
    auto obj = r.create(p.name, p.kind, &err);
    EXPECT_NE(obj, nullptr) << err;
    if (obj) {
      EXPECT_EQ(obj->kind(), p.kind) << p.name;
    }
  }
}

}  // namespace
