#include "models/isobaric_path.h"

#include "models/isobaric_path_impl.h"

namespace smasim::models {

MaterialConstants<double> material_constants(const MaterialParameters& m) {
  MaterialConstants<double> c{};
  for (std::size_t i = 0; i < kMaterialConstantCount; ++i) c[i] = m.*material_constant_fields[i];
  return c;
}

template IsobaricPath<double> isobaric_path<double>(const IsobaricRows&, const PlantParameters&,
                                                    const MaterialConstants<double>&, KineticsVariant,
                                                    const InitialPhase&);

IsobaricPath<double> isobaric_path(const IsobaricRows& rows, const PlantParameters& p,
                                   KineticsVariant variant, const InitialPhase& phase) {
  return isobaric_path<double>(rows, p, material_constants(p.material), variant, phase);
}

}  // namespace smasim::models
