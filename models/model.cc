#include "etsdre/models/model.h"

#include "etsdre/models/fused_dynamics.h"

namespace etsdre {

Model::~Model() = default;
FusedDynamics::~FusedDynamics() = default;

}  // namespace etsdre
