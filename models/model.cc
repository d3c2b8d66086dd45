#include "etsdre/models/model.h"

namespace etsdre {

Model::~Model() = default;

}  // namespace etsdre
