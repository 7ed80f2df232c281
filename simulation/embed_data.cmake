# Writes OUTPUT, a C++ file defining smasim::simulation::embedded_data_texts(),
# from DATA_DIR/scenarios/*.toml and DATA_DIR/gains/*.toml, keyed by
# "<folder>/<name without .toml>".
set(body "")
foreach(folder scenarios gains paper)
  file(GLOB inputs ${DATA_DIR}/${folder}/*.toml)
  list(SORT inputs)
  foreach(file ${inputs})
    get_filename_component(name ${file} NAME_WE)
    file(READ ${file} text)
    string(APPEND body "      {\"${folder}/${name}\", R\"smasim_toml(${text})smasim_toml\"},\n")
  endforeach()
endforeach()
file(WRITE ${OUTPUT}.tmp
"// Generated from data/scenarios/*.toml and data/gains/*.toml by
// simulation/embed_data.cmake; do not edit.
#include \"simulation/embedded_data.h\"

namespace smasim::simulation {
const std::map<std::string, std::string>& embedded_data_texts() {
  static const std::map<std::string, std::string> texts{
${body}  };
  return texts;
}
}  // namespace smasim::simulation
")
file(COPY_FILE ${OUTPUT}.tmp ${OUTPUT} ONLY_IF_DIFFERENT)
