// CLI11's App declared without CLI11, for the headers that only name it in command registrations.
#pragma once

namespace CLI {
class App;
}
