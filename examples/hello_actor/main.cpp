// The smallest hacfrl program: one actor, two message types, a request from outside.
#include <hac/runtime/actor_system.hpp>

#include <cstdio>

struct Greet {
  int times;
};
struct HowMany {};

struct Greeter {
  using Handles = hac::Handles<Greet, HowMany>;
  int greeted = 0;
  void on(const Greet& g) { greeted += g.times; }
  int on(const HowMany&) { return greeted; }
};

int main() {
  hac::ActorSystem sys;
  auto greeter = sys.spawn<Greeter>();
  sys.send(greeter, Greet{3});
  auto n = sys.request<int>(greeter, HowMany{}, std::chrono::seconds(1));
  std::printf("greeted %d times\n", n.value_or(-1));
  return n == 3 ? 0 : 1;
}
