// A session's serialised state for a checkpoint, allocated once at its final size, and the
// release of that memory without stalling the process's other threads. A state of hundreds
// of MiB grown by doubling (as an ostringstream does) is written about twice over into
// fresh pages, and every block it outgrows is unmapped on the way; unmapping a large block
// holds the process's memory-map lock while the kernel frees it (about 100 ms for 512 MiB
// here), and any other thread that touches new memory meanwhile (the network thread
// allocating for a reply) waits for it.
#pragma once

#include <functional>
#include <string>

#include "nn/state_io.h"

namespace tcrl::service {

// Runs write twice: once to count its bytes, then into a string of exactly that size.
// write must write the same bytes both times. Throws std::logic_error if it does not.
std::string sized_state(const std::function<void(nn::StateWriter&)>& write);

// Hands a large string's pages back to the kernel in chunks, each under the shared side of
// the memory-map lock, so that freeing the string afterwards is quick. The string keeps its
// size, but its contents are gone (zeros); call it just before the string is destroyed.
void release_pages(std::string& s);

}  // namespace tcrl::service
