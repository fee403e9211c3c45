#include "evovox/geometry/three_mf.h"

#include <cmath>
#include <memory>

#include <Model/COM/NMR_DLLInterfaces.h>

#include "evovox/materials/input_error.h"

namespace evovox::geometry {
namespace {

struct Release {
  void operator()(NMR::PLib3MFBase* p) const {
    if (p) NMR::lib3mf_release(p);
  }
};
using Handle = std::unique_ptr<NMR::PLib3MFBase, Release>;

class Lib3mfCall {
 public:
  explicit Lib3mfCall(std::string path) : path_(std::move(path)) {}
  // lib3mf reports failures as result codes; turn them into InputErrors that name the file.
  void operator()(LIB3MFRESULT result, const char* what, NMR::PLib3MFBase* instance = nullptr) const {
    if (result == LIB3MF_OK) return;
    std::string detail;
    if (instance) {
      DWORD code = 0;
      LPCSTR message = nullptr;
      if (NMR::lib3mf_getlasterror(instance, &code, &message) == LIB3MF_OK && message) detail = std::string(": ") + message;
    }
    throw InputError(path_ + ": 3MF " + what + " failed (lib3mf error " + std::to_string(result) + detail + ")");
  }

 private:
  std::string path_;
};

std::string object_name(NMR::PLib3MFModelMeshObject* object) {
  ULONG needed = 0;
  if (NMR::lib3mf_object_getnameutf8(object, nullptr, 0, &needed) != LIB3MF_OK) return {};
  std::string name(needed + 1, '\0');
  if (NMR::lib3mf_object_getnameutf8(object, name.data(), needed + 1, &needed) != LIB3MF_OK) return {};
  name.resize(needed);
  return name;
}

}  // namespace

void write_3mf(const std::vector<MaterialBody>& bodies, const std::filesystem::path& path) {
  const Lib3mfCall call(path.string());
  if (bodies.empty()) throw InputError(path.string() + ": nothing to write, the layout has no occupied voxel");
  const double unit_m = bodies.front().surface.unit_m;
  DWORD unit = 0;
  if (std::abs(unit_m - 1e-3) < 1e-15) {
    unit = NMR::MODELUNIT_MILLIMETER;
  } else if (unit_m == 1.0) {
    unit = NMR::MODELUNIT_METER;
  } else {
    throw InputError(path.string() + ": 3MF export supports millimetres or metres, not " + std::to_string(unit_m) + " m");
  }
  NMR::PLib3MFModel* raw_model = nullptr;
  call(NMR::lib3mf_createmodel(&raw_model), "model creation");
  const Handle model(raw_model);
  call(NMR::lib3mf_model_setunit(raw_model, unit), "setting the unit", raw_model);

  NMR::PLib3MFModelBaseMaterial* raw_group = nullptr;
  call(NMR::lib3mf_model_addbasematerialgroup(raw_model, &raw_group), "adding base materials", raw_model);
  const Handle group(raw_group);
  DWORD group_id = 0;
  call(NMR::lib3mf_resource_getresourceid(raw_group, &group_id), "reading the material group id", raw_group);

  for (const MaterialBody& body : bodies) {
    if (body.surface.unit_m != unit_m) throw InputError(path.string() + ": all bodies must share one unit");
    DWORD material_index = 0;
    call(NMR::lib3mf_basematerial_addmaterialutf8(raw_group, body.name.c_str(), body.color.r, body.color.g,
                                                   body.color.b, &material_index),
         "adding a base material", raw_group);

    std::vector<NMR::MODELMESHVERTEX> vertices(body.surface.vertices.size());
    for (std::size_t i = 0; i < vertices.size(); ++i)
      for (std::size_t k = 0; k < 3; ++k) vertices[i].m_fPosition[k] = static_cast<FLOAT>(body.surface.vertices[i][k]);
    std::vector<NMR::MODELMESHTRIANGLE> triangles(body.surface.triangles.size());
    for (std::size_t i = 0; i < triangles.size(); ++i)
      for (std::size_t k = 0; k < 3; ++k) triangles[i].m_nIndices[k] = static_cast<DWORD>(body.surface.triangles[i][k]);

    NMR::PLib3MFModelMeshObject* raw_object = nullptr;
    call(NMR::lib3mf_model_addmeshobject(raw_model, &raw_object), "adding a mesh object", raw_model);
    const Handle object(raw_object);
    call(NMR::lib3mf_object_setnameutf8(raw_object, body.name.c_str()), "naming an object", raw_object);
    call(NMR::lib3mf_meshobject_setgeometry(raw_object, vertices.data(), static_cast<DWORD>(vertices.size()),
                                            triangles.data(), static_cast<DWORD>(triangles.size())),
         "setting a mesh", raw_object);
    NMR::PLib3MFDefaultPropertyHandler* raw_handler = nullptr;
    call(NMR::lib3mf_object_createdefaultpropertyhandler(raw_object, &raw_handler), "assigning a material", raw_object);
    const Handle handler(raw_handler);
    call(NMR::lib3mf_defaultpropertyhandler_setbasematerial(raw_handler, group_id, material_index),
         "assigning a material", raw_handler);
    NMR::PLib3MFModelBuildItem* raw_item = nullptr;
    call(NMR::lib3mf_model_addbuilditem(raw_model, raw_object, nullptr, &raw_item), "adding a build item", raw_model);
    const Handle item(raw_item);
  }

  NMR::PLib3MFModelWriter* raw_writer = nullptr;
  call(NMR::lib3mf_model_querywriter(raw_model, "3mf", &raw_writer), "creating the writer", raw_model);
  const Handle writer(raw_writer);
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  call(NMR::lib3mf_writer_writetofileutf8(raw_writer, tmp.c_str()), "writing", raw_writer);
  std::filesystem::rename(tmp, path);
}

std::vector<MaterialBody> read_3mf(const std::filesystem::path& path) {
  const Lib3mfCall call(path.string());
  if (!std::filesystem::is_regular_file(path)) throw InputError(path.string() + ": no such file");
  NMR::PLib3MFModel* raw_model = nullptr;
  call(NMR::lib3mf_createmodel(&raw_model), "model creation");
  const Handle model(raw_model);
  NMR::PLib3MFModelReader* raw_reader = nullptr;
  call(NMR::lib3mf_model_queryreader(raw_model, "3mf", &raw_reader), "creating the reader", raw_model);
  const Handle reader(raw_reader);
  call(NMR::lib3mf_reader_readfromfileutf8(raw_reader, path.c_str()), "reading", raw_reader);
  DWORD unit = 0;
  call(NMR::lib3mf_model_getunit(raw_model, &unit), "reading the unit", raw_model);
  const double unit_m = unit == NMR::MODELUNIT_METER        ? 1.0
                        : unit == NMR::MODELUNIT_CENTIMETER ? 1e-2
                        : unit == NMR::MODELUNIT_MICROMETER ? 1e-6
                        : unit == NMR::MODELUNIT_INCH       ? 0.0254
                        : unit == NMR::MODELUNIT_FOOT       ? 0.3048
                                                            : 1e-3;

  std::vector<MaterialBody> bodies;
  NMR::PLib3MFModelResourceIterator* raw_iterator = nullptr;
  call(NMR::lib3mf_model_getmeshobjects(raw_model, &raw_iterator), "listing objects", raw_model);
  const Handle iterator(raw_iterator);
  for (;;) {
    BOOL has_next = false;
    call(NMR::lib3mf_resourceiterator_movenext(raw_iterator, &has_next), "listing objects", raw_iterator);
    if (!has_next) break;
    NMR::PLib3MFModelResource* raw_resource = nullptr;
    call(NMR::lib3mf_resourceiterator_getcurrent(raw_iterator, &raw_resource), "listing objects", raw_iterator);
    const Handle resource(raw_resource);
    auto* object = static_cast<NMR::PLib3MFModelMeshObject*>(raw_resource);

    MaterialBody body;
    body.name = object_name(object);
    body.surface.unit_m = unit_m;
    DWORD vertex_count = 0;
    DWORD triangle_count = 0;
    call(NMR::lib3mf_meshobject_getvertexcount(object, &vertex_count), "reading a mesh", object);
    call(NMR::lib3mf_meshobject_gettrianglecount(object, &triangle_count), "reading a mesh", object);
    std::vector<NMR::MODELMESHVERTEX> vertices(vertex_count);
    std::vector<NMR::MODELMESHTRIANGLE> triangles(triangle_count);
    if (vertex_count > 0) {
      call(NMR::lib3mf_meshobject_getvertices(object, vertices.data(), vertex_count, nullptr), "reading a mesh", object);
    }
    if (triangle_count > 0) {
      call(NMR::lib3mf_meshobject_gettriangleindices(object, triangles.data(), triangle_count, nullptr),
           "reading a mesh", object);
    }
    for (const auto& v : vertices) body.surface.vertices.push_back({v.m_fPosition[0], v.m_fPosition[1], v.m_fPosition[2]});
    for (const auto& t : triangles) {
      body.surface.triangles.push_back(
          {static_cast<int>(t.m_nIndices[0]), static_cast<int>(t.m_nIndices[1]), static_cast<int>(t.m_nIndices[2])});
    }

    NMR::PLib3MFDefaultPropertyHandler* raw_handler = nullptr;
    call(NMR::lib3mf_object_createdefaultpropertyhandler(object, &raw_handler), "reading a material", object);
    const Handle handler(raw_handler);
    DWORD group_id = 0;
    DWORD material_index = 0;
    if (NMR::lib3mf_defaultpropertyhandler_getbasematerial(raw_handler, &group_id, &material_index) == LIB3MF_OK) {
      NMR::PLib3MFModelBaseMaterial* raw_group = nullptr;
      call(NMR::lib3mf_model_getbasematerialbyid(raw_model, group_id, &raw_group), "reading a material", raw_model);
      const Handle group(raw_group);
      ULONG needed = 0;
      call(NMR::lib3mf_basematerial_getnameutf8(raw_group, material_index, nullptr, 0, &needed), "reading a material",
           raw_group);
      std::string material(needed + 1, '\0');
      call(NMR::lib3mf_basematerial_getnameutf8(raw_group, material_index, material.data(), needed + 1, &needed),
           "reading a material", raw_group);
      material.resize(needed);
      BYTE alpha = 0;
      call(NMR::lib3mf_basematerial_getdisplaycolor(raw_group, material_index, &body.color.r, &body.color.g,
                                                    &body.color.b, &alpha),
           "reading a colour", raw_group);
      body.base_material = material;
    }
    bodies.push_back(std::move(body));
  }
  return bodies;
}

}  // namespace evovox::geometry
