#include <catch2/catch.hpp>

#include <sstream>

#include "nn/rng.h"
#include "service/sized_state.h"

using namespace tcrl;

TEST_CASE("a sized state holds exactly what a stream would have", "[checkpoint]") {
  nn::Matrix m = nn::Matrix::Random(300, 7);
  nn::Rng rng(5);
  const auto write = [&](nn::StateWriter& out) {
    out.u64(42);
    out.matrix(m);
    out.f32(0.5f);
    out.bytes("tail");
    out.rng(rng);
  };
  std::ostringstream stream;
  nn::StateWriter reference(stream);
  write(reference);
  const std::string state = service::sized_state(write);
  CHECK(state.size() == stream.str().size());
  CHECK(state == stream.str());
}

TEST_CASE("a state that writes more the second time is refused, not cut", "[checkpoint]") {
  int calls = 0;
  CHECK_THROWS_AS(service::sized_state([&](nn::StateWriter& out) {
                    out.u64(1);
                    if (++calls == 2) out.u64(2);
                  }),
                  std::logic_error);
}

TEST_CASE("releasing a large state's pages keeps the string usable until it is freed", "[checkpoint]") {
  std::string big(std::size_t{80} << 20, 'x');
  service::release_pages(big);
  CHECK(big.size() == std::size_t{80} << 20);
  CHECK(big.front() == 'x');  // the first page, shared with the allocator's header, is kept
  CHECK(big[big.size() / 2] == '\0');  // whole pages inside went back to the kernel
  std::string small(1000, 'y');
  service::release_pages(small);  // too small to be worth it: untouched
  CHECK(small == std::string(1000, 'y'));
}
