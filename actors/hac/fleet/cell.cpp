#include "hac/fleet/cell.hpp"
