// Everything normalkit offers, in one include.
#pragma once

#include "normalkit/analysis.hpp"
#include "normalkit/corners.hpp"
#include "normalkit/error.hpp"
#include "normalkit/face_order.hpp"
#include "normalkit/generate.hpp"
#include "normalkit/io.hpp"
#include "normalkit/mesh.hpp"
#include "normalkit/normals.hpp"
#include "normalkit/orient.hpp"
#include "normalkit/split.hpp"
#include "normalkit/threads.hpp"
#include "normalkit/topology.hpp"
#include "normalkit/weld.hpp"
