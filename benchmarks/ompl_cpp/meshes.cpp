#include "meshes.hpp"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <limits>
#include <sstream>
#include <stdexcept>

namespace runner
{
    namespace
    {
        // OMPL.app's flags in RigidBodyGeometry::addRobotMesh / addEnvironmentMesh.
        constexpr unsigned int kOmplAppFlags = aiProcess_GenNormals | aiProcess_Triangulate |
                                               aiProcess_JoinIdenticalVertices |
                                               aiProcess_SortByPType | aiProcess_OptimizeGraph;

        Vec3 toVec(const aiVector3D &v)
        {
            return {static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)};
        }

        void grow(Vec3 &lo, Vec3 &hi, const Vec3 &p, bool first)
        {
            for (int k = 0; k < 3; ++k)
            {
                lo[k] = first ? p[k] : std::min(lo[k], p[k]);
                hi[k] = first ? p[k] : std::max(hi[k], p[k]);
            }
        }

        // Walk the node tree like scene::extractTriangles and scene::sceneCenter: the
        // transform accumulates from the root (aiMatrix4x4 products in float, as assimp).
        void walk(const aiScene *scene, const aiNode *node, aiMatrix4x4 transform, LoadedMesh &out,
                  double sum[3])
        {
            transform *= node->mTransformation;
            for (unsigned int i = 0; i < node->mNumMeshes; ++i)
            {
                const aiMesh *mesh = scene->mMeshes[node->mMeshes[i]];
                ++out.meshCount;
                out.faceCount += mesh->mNumFaces;
                for (unsigned int j = 0; j < mesh->mNumVertices; ++j)
                {
                    const Vec3 p = toVec(transform * mesh->mVertices[j]);
                    grow(out.vertexMin, out.vertexMax, p, out.vertexCount == 0);
                    for (int k = 0; k < 3; ++k)
                        sum[k] += p[k];
                    ++out.vertexCount;
                }
                for (unsigned int j = 0; j < mesh->mNumFaces; ++j)
                {
                    const aiFace &face = mesh->mFaces[j];
                    if (face.mNumIndices != 3)
                        continue;
                    for (unsigned int k = 0; k < 3; ++k)
                    {
                        const Vec3 p = toVec(transform * mesh->mVertices[face.mIndices[k]]);
                        grow(out.triangleMin, out.triangleMax, p, out.triangles.empty());
                        out.triangles.push_back(p);
                    }
                }
            }
            for (unsigned int n = 0; n < node->mNumChildren; ++n)
                walk(scene, node->mChildren[n], transform, out, sum);
        }

        void writeVec(std::ostringstream &os, const Vec3 &v)
        {
            os << '[' << v[0] << ", " << v[1] << ", " << v[2] << ']';
        }
    }  // namespace

    LoadedMesh loadMesh(const std::string &path)
    {
        Assimp::Importer importer;
        const aiScene *scene = importer.ReadFile(path.c_str(), kOmplAppFlags);
        if (scene == nullptr)
            throw std::runtime_error(path + ": assimp cannot read it (" +
                                     importer.GetErrorString() + ")");
        if (!scene->HasMeshes())
            throw std::runtime_error(path + ": the file has no mesh");
        LoadedMesh out;
        out.path = path;
        double sum[3] = {0.0, 0.0, 0.0};
        walk(scene, scene->mRootNode, aiMatrix4x4(), out, sum);
        if (out.triangles.empty())
            throw std::runtime_error(path + ": the file has no triangle");
        for (int k = 0; k < 3; ++k)
            out.vertexMean[k] = sum[k] / static_cast<double>(out.vertexCount);
        return out;
    }

    std::string describeJson(const LoadedMesh &mesh)
    {
        std::ostringstream os;
        os.precision(std::numeric_limits<double>::max_digits10);
        os << "{\"path\": \"" << mesh.path << "\", \"meshes\": " << mesh.meshCount
           << ", \"faces\": " << mesh.faceCount << ", \"triangles\": " << mesh.triangles.size() / 3
           << ", \"vertices\": " << mesh.vertexCount << ", \"vertex_mean\": ";
        writeVec(os, mesh.vertexMean);
        os << ", \"triangle_min\": ";
        writeVec(os, mesh.triangleMin);
        os << ", \"triangle_max\": ";
        writeVec(os, mesh.triangleMax);
        os << ", \"vertex_min\": ";
        writeVec(os, mesh.vertexMin);
        os << ", \"vertex_max\": ";
        writeVec(os, mesh.vertexMax);
        os << "}";
        return os.str();
    }
}  // namespace runner
