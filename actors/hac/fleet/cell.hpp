#pragma once
/// \file
/// The cell actor: one per passable grid cell, the owner of that cell's reservation (the
/// reservation point of Phase 2). Idle cells cost memory only: a cell is an 88-byte actor
/// control block plus this state.

#include "hac/fleet/protocol.hpp"
#include "hac/runtime/actor_system.hpp"

namespace hac::fleet {

class Cell {
 public:
  using Handles = hac::Handles<>;
  explicit Cell(CellIndex index) : index_(index) {}
  CellIndex index() const { return index_; }

 private:
  CellIndex index_;
};

}  // namespace hac::fleet
