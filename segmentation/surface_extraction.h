// A mask's boundary as a closed triangle surface in LPS mm.
//
// Flying edges (Schroeder, Maynard & Geveci 2015, a faster marching cubes) contours the mask at 0.5,
// halfway between outside (0) and inside (1) voxel centres. The staircase this leaves is removed by
// windowed-sinc smoothing (Taubin, Zhang & Golub 1996): a low-pass filter on the mesh signal that,
// unlike Laplacian smoothing, does not shrink the surface, so vessel radii survive. Decimation, when
// asked for, keeps the topology (vtkDecimatePro with PreserveTopology). VTK's images carry no direction
// matrix, so the contour is made in index space scaled by the spacing and mapped to LPS here:
// x_LPS = origin + direction · (spacing ∘ index). Triangles are oriented with normals pointing out
// (a direction matrix with determinant −1 would otherwise turn them inward).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "segmentation/surface.h"
#include "segmentation/volume_io.h"

namespace hepaflow {

struct SurfaceOptions {
  int smoothing_iterations = 20;    // windowed-sinc iterations (0: no smoothing)
  double smoothing_passband = 0.1;  // windowed-sinc pass band in (0, 2]; smaller smooths more
  double decimate_reduction = 0.0;  // fraction of triangles to remove, in [0, 1) (0: none)
  // A mask whose largest voxel spacing exceeds this multiple of its smallest (CT with thick slices)
  // is contoured from its signed distance interpolated onto isotropic voxels (shape-based
  // interpolation) instead of from its voxels: a vessel then runs smoothly between slices instead of
  // in slice-thick steps, whose corners become spurious branches. 0: never. 2, chosen by measurement
  // on 0.95 x 0.95 x 3.75 mm grids: on eight thick-slice phantom trees the cleaned networks reach 101
  // of the 143 true terminals instead of 87, with fewer unmatched ones (26 against 31); on the MSD
  // hepatic veins the terminals shorter than two parent radii fall from 27% to 12%. Grids of 1.25 mm
  // slices at 0.7 mm pixels (ratio 1.8) are contoured voxel by voxel as before.
  double anisotropy_limit = 2.0;

  template <class Fields>
  void fields(Fields& f) {
    f("smoothing_iterations", smoothing_iterations, "windowed-sinc smoothing iterations (0: none)");
    f("smoothing_passband", smoothing_passband,
      "windowed-sinc pass band in (0, 2]; smaller values smooth more; the volume is preserved");
    f("decimate_reduction", decimate_reduction,
      "fraction of the surface's triangles to remove, topology preserved (0: no decimation)");
    f("anisotropy_limit", anisotropy_limit,
      "masks whose largest/smallest voxel spacing exceeds this are contoured from their signed distance "
      "interpolated to isotropic voxels (thick CT slices; 0: never)");
  }
  void check() const;
};

// The surface of `mask` (every component, each a closed shell); see anisotropy_limit for thick slices. An
// Error naming `item` when the mask is empty or when the surface is not a closed 2-manifold (which marching
// cubes on a padded mask does not produce; the check guards the contract with the centerline stage).
TriangleMesh extract_surface(const Mask& mask, const SurfaceOptions& options, const std::string& item);

// The surface {field = level} of a continuous image -- a distance map, a probability map, a
// partial-volume image -- with the voxels above `level` inside, contoured by flying edges (linear
// interpolation along voxel edges: sub-voxel accurate where the field is smooth, unlike a mask's
// staircase) and finished as extract_surface does. An Error naming `item` when no voxel is above the
// level, a value is not finite, or the surface is not a closed 2-manifold. The image border counts as
// outside.
TriangleMesh extract_isosurface(const Volume& field, double level, const SurfaceOptions& options,
                                const std::string& item);

// The signed distance to the boundary of `mask` (mm, positive inside, zero halfway between an inside
// and an outside voxel centre) over the mask's bounding box plus two voxels, resampled trilinearly
// onto voxels of the mask's smallest spacing: the field that shape-based interpolation contours.
Volume isotropic_signed_distance(const Mask& mask, const std::string& item);

// Edges and the Euler characteristic, to check a surface is a closed, consistently oriented 2-manifold.
struct MeshTopology {
  std::size_t n_vertices = 0;  // vertices used by a triangle
  std::size_t n_edges = 0;
  std::size_t n_triangles = 0;
  std::size_t n_boundary_edges = 0;     // edges of one triangle only (holes)
  std::size_t n_nonmanifold_edges = 0;  // edges of three or more triangles
  std::size_t n_misoriented_edges = 0;  // edges that two triangles traverse in the same direction
  long euler_characteristic = 0;        // V − E + F; 2 per closed genus-0 shell

  bool closed_manifold() const {
    return n_boundary_edges == 0 && n_nonmanifold_edges == 0 && n_misoriented_edges == 0;
  }
};
MeshTopology mesh_topology(const TriangleMesh& mesh);

// Signed volume (mm³) enclosed by a closed mesh: positive when its normals point out.
double enclosed_volume_mm3(const TriangleMesh& mesh);

// Binary STL and VTK XML polydata (with SPACE=LPS, LengthUnit=mm), both written atomically.
void write_surface_stl(const std::filesystem::path& file, const TriangleMesh& mesh);
void write_surface_vtp(const std::filesystem::path& file, const TriangleMesh& mesh);

}  // namespace hepaflow
