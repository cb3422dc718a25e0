/* DICOM series through GDCM (libgdcm-dev): the one C++ file of the
 * library, behind sc_load_dicom's C API (io.h).
 *
 * A folder (or any file of a series, which stands for its folder and its
 * series) is scanned for the files GDCM recognises; their series are told
 * apart by SeriesInstanceUID.  The slices of the chosen series are sorted
 * by position along the slice normal (ImagePositionPatient ·
 * (row × column of ImageOrientationPatient)), not by InstanceNumber, and
 * decoded by gdcm::ImageReader, which handles the transfer syntaxes GDCM
 * was built with (on Debian: implicit/explicit little and big endian,
 * JPEG baseline/lossless, JPEG-LS, JPEG 2000, RLE, deflate).  DICOM's
 * patient space is LPS; to_patient is turned to RAS.
 */
#include <shearcast/io.h>

#include <gdcmDirectory.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmScanner.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>
#include <climits>
#include <cstdlib>
#include <sys/stat.h>

namespace {

/* GDCM's warnings and errors, kept from stderr (the library prints
 * nothing) and read: GDCM zero-fills the pixel data of a truncated file
 * with only a warning, "Incomplete Pixel Data found". */
std::ostringstream gdcm_log;

const gdcm::Tag T_SERIES(0x0020, 0x000e), T_DESC(0x0008, 0x103e),
    T_IPP(0x0020, 0x0032), T_IOP(0x0020, 0x0037), T_SPACING(0x0028, 0x0030),
    T_ROWS(0x0028, 0x0010), T_COLS(0x0028, 0x0011), T_THICK(0x0018, 0x0050);

struct slice_file {
    std::string path;
    double ipp[3], dist;
};

/* n numbers separated by '\' (a DICOM multi-valued decimal string) */
bool numbers(const char *s, double *v, int n)
{
    if (!s)
        return false;
    for (int k = 0; k < n; k++) {
        char *end;
        v[k] = strtod(s, &end);
        if (end == s || !std::isfinite(v[k]))
            return false;
        while (*end == ' ')
            end++;
        if (k < n - 1 && *end != '\\')
            return false;
        s = end + 1;
    }
    return true;
}

std::string trimmed(const char *s)
{
    std::string t = s ? s : "";
    while (!t.empty() && (t.back() == ' ' || t.back() == '\0'))
        t.pop_back();
    return t;
}

/* real (resolved) lies in root or below it, as sc_path_inside */
bool inside(const char *root, const char *real)
{
    size_t n = strlen(root);
    return strncmp(real, root, n) == 0 && (real[n] == '/' || real[n] == '\0');
}

std::string base_name(const std::string &p)
{
    size_t k = p.find_last_of('/');
    return k == std::string::npos ? p : p.substr(k + 1);
}

/* The message for several series: each UID, its description and count. */
int several(sc_context *ctx, const char *path, const char *what,
            const std::map<std::string, std::vector<std::string>> &series,
            const gdcm::Scanner &sc)
{
    std::string list;
    for (const auto &s : series) {
        std::string desc = trimmed(sc.GetValue(s.second[0].c_str(), T_DESC));
        char part[512];
        snprintf(part, sizeof part, "%s%s (%s, %zu file%s)", list.empty() ? "" : "; ",
                 s.first.c_str(), desc.empty() ? "no description" : desc.c_str(),
                 s.second.size(), s.second.size() == 1 ? "" : "s");
        list += part;
    }
    return sc_error(ctx, SC_EINVAL, "%s: %s: %s; pick one with --series UID", path,
                    what, list.c_str());
}

/* Reads the sorted slices into *out. */
int read_slices(sc_context *ctx, const std::vector<slice_file> &files, int rows,
                int cols, size_t max_bytes, sc_volume **out)
{
    const int64_t nz = (int64_t)files.size();
    sc_volume *vol = NULL;
    std::vector<double> slope(files.size()), inter(files.size());
    size_t plane = 0;
    for (size_t k = 0; k < files.size(); k++) {
        const char *p = files[k].path.c_str();
        gdcm::ImageReader r;
        r.SetFileName(p);
        gdcm_log.str("");
        if (!r.Read() || gdcm_log.str().find("Incomplete Pixel Data") != std::string::npos) {
            sc_volume_destroy(&vol);
            return sc_error(ctx, SC_EFORMAT, "%s: GDCM cannot read the image (truncated, "
                            "corrupt or not an image)", p);
        }
        const gdcm::Image &im = r.GetImage();
        const gdcm::PixelFormat &pf = im.GetPixelFormat();
        const unsigned bits = pf.GetBitsAllocated(), spp = pf.GetSamplesPerPixel();
        const int sgn = pf.GetPixelRepresentation() == 1;
        const char *why = NULL;
        if (im.GetNumberOfDimensions() > 2 && im.GetDimension(2) > 1)
            why = "a multi-frame image (one frame per file is supported)";
        else if (spp != 1)
            why = "more than one sample per pixel (colour images are not supported)";
        else if (bits != 8 && bits != 16)
            why = "bits allocated not 8 or 16";
        else if ((int)im.GetDimension(0) != cols || (int)im.GetDimension(1) != rows)
            why = "image size differs from its Rows/Columns";
        if (why) {
            sc_volume_destroy(&vol);
            return sc_error(ctx, SC_EUNSUPPORTED, "%s: %s (%ux%u, %u bits, %u samples)",
                            p, why, im.GetDimension(0), im.GetDimension(1), bits, spp);
        }
        sc_dtype t = bits == 8 ? (sgn ? SC_I8 : SC_U8) : (sgn ? SC_I16 : SC_U16);
        /* native pixel data shorter than Rows x Columns (a truncated file,
         * absurd dims): refused before anything is allocated or read */
        const double want = (double)rows * cols * (bits / 8);
        const gdcm::ByteValue *bv = im.GetDataElement().GetByteValue();
        if (bv && (double)bv->GetLength() < want) {
            sc_volume_destroy(&vol);
            return sc_error(ctx, SC_EFORMAT, "%s: pixel data of %u bytes, expected %.0f "
                            "for %dx%d %u-bit pixels (truncated file, or wrong Rows/"
                            "Columns)", p, (unsigned)bv->GetLength(), want, cols, rows,
                            bits);
        }
        if (!vol) {
            const int64_t dim[3] = {cols, rows, nz};
            if (sc_volume_create(ctx, dim, t, max_bytes, &vol))
                return sc_error_prefix(ctx, p);
            plane = (size_t)rows * (size_t)cols * sc_dtype_size(t);
        } else if (vol->type != t) {
            sc_volume_destroy(&vol);
            return sc_error(ctx, SC_EFORMAT, "%s: %s voxels among %s slices (mixed "
                            "pixel formats in one series)", p, sc_dtype_name(t),
                            sc_dtype_name(vol->type));
        }
        if (im.GetBufferLength() != plane ||
            !im.GetBuffer((char *)vol->data + plane * k)) {
            sc_volume_destroy(&vol);
            return sc_error(ctx, SC_EFORMAT, "%s: GDCM cannot decode the pixel data "
                            "(%lu bytes, expected %zu)", p, im.GetBufferLength(), plane);
        }
        slope[k] = im.GetSlope();
        inter[k] = im.GetIntercept();
        if (!std::isfinite(slope[k]) || !std::isfinite(inter[k]) || slope[k] == 0.0) {
            sc_volume_destroy(&vol);
            return sc_error(ctx, SC_EFORMAT, "%s: RescaleSlope %g, RescaleIntercept %g: "
                            "expected finite numbers, a slope other than 0", p, slope[k],
                            inter[k]);
        }
    }
    bool same = true;
    for (size_t k = 1; k < files.size(); k++)
        same = same && slope[k] == slope[0] && inter[k] == inter[0];
    if (same) {
        vol->slope = slope[0];
        vol->inter = inter[0];
        *out = vol;
        return SC_OK;
    }
    /* a rescale per slice (PET): float32 data values */
    const int64_t dim[3] = {vol->dim[0], vol->dim[1], vol->dim[2]};
    sc_volume *f = NULL;
    if (sc_volume_create(ctx, dim, SC_F32, max_bytes, &f)) {
        sc_volume_destroy(&vol);
        return sc_error_prefix(ctx, "a rescale per slice needs float32 data");
    }
    const int64_t per = dim[0] * dim[1];
    float *d = (float *)f->data;
    for (int64_t k = 0; k < dim[2]; k++)
        for (int64_t i = 0; i < per; i++) {
            int64_t idx = k * per + i;
            double s;
            switch (vol->type) {
            case SC_U8: s = ((const uint8_t *)vol->data)[idx]; break;
            case SC_I8: s = ((const int8_t *)vol->data)[idx]; break;
            case SC_U16: s = ((const uint16_t *)vol->data)[idx]; break;
            default: s = ((const int16_t *)vol->data)[idx]; break;
            }
            d[idx] = (float)(s * slope[k] + inter[k]);
        }
    sc_volume_destroy(&vol);
    *out = f;
    return SC_OK;
}

/* The orientation letters of the three index axes of an RAS matrix. */
void letters(const double m[12], char out[4])
{
    static const char pos[] = "RAS", neg[] = "LPI";
    for (int a = 0; a < 3; a++) {
        int best = 0;
        for (int r = 1; r < 3; r++)
            if (std::fabs(m[4 * r + a]) > std::fabs(m[4 * best + a]))
                best = r;
        out[a] = m[4 * best + a] > 0 ? pos[best] : neg[best];
    }
    out[3] = '\0';
}

int load(sc_context *ctx, const char *path, const sc_load_options *opts, sc_volume **out)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return sc_error(ctx, SC_EIO, "%s: cannot open: %s", path, strerror(errno));
    const bool is_dir = S_ISDIR(st.st_mode);
    std::string dir = path;
    if (!is_dir) {
        size_t k = dir.find_last_of('/');
        dir = k == std::string::npos ? "." : k == 0 ? "/" : dir.substr(0, k);
    }
    gdcm::Directory d;
    d.Load(dir, false);
    gdcm::Scanner sc;
    const gdcm::Tag tags[] = {T_SERIES, T_DESC, T_IPP, T_IOP, T_SPACING, T_ROWS, T_COLS,
                              T_THICK};
    for (const gdcm::Tag &t : tags)
        sc.AddTag(t);
    if (!sc.Scan(d.GetFilenames()))
        return sc_error(ctx, SC_EIO, "%s: cannot scan the folder for DICOM files", path);
    std::map<std::string, std::vector<std::string>> series;
    for (const std::string &f : d.GetFilenames()) {
        char real[PATH_MAX];
        /* a jail (the server): only files that resolve inside it */
        if (opts->data_root && (!realpath(f.c_str(), real) || !inside(opts->data_root, real)))
            continue;
        if (sc.IsKey(f.c_str()))
            series[trimmed(sc.GetValue(f.c_str(), T_SERIES))].push_back(f);
    }
    if (series.empty())
        return sc_error(ctx, SC_EFORMAT, "%s: no DICOM files%s", path,
                        is_dir ? " in the folder" : " (GDCM does not read it as DICOM)");
    std::string uid;
    if (opts->series && *opts->series) {
        uid = opts->series;
        if (!series.count(uid))
            return several(ctx, path, ("no series " + uid + " here; the series are")
                                          .c_str(), series, sc);
    } else if (!is_dir) {
        if (!sc.IsKey(path))
            return sc_error(ctx, SC_EFORMAT, "%s: not a DICOM file", path);
        uid = trimmed(sc.GetValue(path, T_SERIES));
    } else if (series.size() > 1) {
        return several(ctx, path, "several series in the folder", series, sc);
    } else {
        uid = series.begin()->first;
    }
    const std::vector<std::string> &names = series[uid];
    if (names.size() > SC_MAX_DIM)
        return sc_error(ctx, SC_ELIMIT, "%s: series %s has %zu slices, expected at most "
                        "%d", path, uid.c_str(), names.size(), SC_MAX_DIM);

    /* the geometry of every slice: the same orientation, size and spacing */
    double iop[6] = {0}, ps[2] = {0}, n[3];
    long rows = 0, cols = 0;
    std::vector<slice_file> files;
    for (size_t k = 0; k < names.size(); k++) {
        const char *f = names[k].c_str();
        slice_file s;
        double o[6], p2[2];
        s.path = names[k];
        const char *vr = sc.GetValue(f, T_ROWS), *vc = sc.GetValue(f, T_COLS);
        long r = vr ? strtol(vr, NULL, 10) : 0, c = vc ? strtol(vc, NULL, 10) : 0;
        if (!vr || !vc)
            return sc_error(ctx, SC_EFORMAT, "%s: no Rows (0028,0010) or Columns "
                            "(0028,0011)", f);
        if (r < 1 || c < 1 || r > SC_MAX_DIM || c > SC_MAX_DIM)
            return sc_error(ctx, SC_EFORMAT, "%s: %ld rows x %ld columns, expected "
                            "1..%d each", f, r, c, SC_MAX_DIM);
        if (!numbers(sc.GetValue(f, T_IPP), s.ipp, 3))
            return sc_error(ctx, SC_EFORMAT, "%s: no ImagePositionPatient (0020,0032) "
                            "of 3 numbers: the slices cannot be placed", f);
        if (!numbers(sc.GetValue(f, T_IOP), o, 6))
            return sc_error(ctx, SC_EFORMAT, "%s: no ImageOrientationPatient "
                            "(0020,0037) of 6 numbers", f);
        if (!numbers(sc.GetValue(f, T_SPACING), p2, 2) || !(p2[0] > 0) || !(p2[1] > 0))
            return sc_error(ctx, SC_EFORMAT, "%s: no PixelSpacing (0028,0030) of two "
                            "positive numbers", f);
        if (k == 0) {
            memcpy(iop, o, sizeof iop);
            memcpy(ps, p2, sizeof ps);
            rows = r;
            cols = c;
            n[0] = o[1] * o[5] - o[2] * o[4];
            n[1] = o[2] * o[3] - o[0] * o[5];
            n[2] = o[0] * o[4] - o[1] * o[3];
            double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (!(len > 1e-3))
                return sc_error(ctx, SC_EFORMAT, "%s: ImageOrientationPatient rows and "
                                "columns are parallel (no slice normal)", f);
            for (double &x : n)
                x /= len;
        } else {
            if (r != rows || c != cols)
                return sc_error(ctx, SC_EFORMAT, "%s: %ldx%ld pixels, but %s has "
                                "%ldx%ld (mixed sizes in series %s)", f, c, r,
                                names[0].c_str(), cols, rows, uid.c_str());
            for (int q = 0; q < 6; q++)
                if (std::fabs(o[q] - iop[q]) > 1e-4)
                    return sc_error(ctx, SC_EFORMAT, "%s: ImageOrientationPatient "
                                    "differs from %s's (slices of series %s are not "
                                    "parallel)", f, names[0].c_str(), uid.c_str());
            if (std::fabs(p2[0] - ps[0]) > 1e-4 || std::fabs(p2[1] - ps[1]) > 1e-4)
                return sc_error(ctx, SC_EFORMAT, "%s: PixelSpacing %g\\%g differs from "
                                "%s's %g\\%g", f, p2[0], p2[1], names[0].c_str(), ps[0],
                                ps[1]);
        }
        s.dist = s.ipp[0] * n[0] + s.ipp[1] * n[1] + s.ipp[2] * n[2];
        files.push_back(s);
    }
    std::sort(files.begin(), files.end(),
              [](const slice_file &a, const slice_file &b) { return a.dist < b.dist; });
    /* equal steps along the normal: each the median step (a missing slice
     * makes one step twice the others) */
    double dz = 0.0;
    if (files.size() > 1) {
        std::vector<double> steps;
        for (size_t k = 1; k < files.size(); k++)
            steps.push_back(files[k].dist - files[k - 1].dist);
        std::vector<double> sorted = steps;
        std::sort(sorted.begin(), sorted.end());
        const double med = sorted[sorted.size() / 2];
        for (size_t k = 1; k < files.size(); k++) {
            const double step = steps[k - 1];
            if (!(step > 1e-4))
                return sc_error(ctx, SC_EFORMAT, "%s and %s: two slices at %g mm along "
                                "the normal (duplicate positions)", files[k - 1].path.c_str(),
                                files[k].path.c_str(), files[k].dist);
            if (std::fabs(step - med) > 1e-3 + 1e-3 * med)
                return sc_error(ctx, SC_EFORMAT, "%s: %g mm from the slice before it (%s), "
                                "but the other slices are %g mm apart (inconsistent "
                                "spacing: a missing slice?)", files[k].path.c_str(), step,
                                base_name(files[k - 1].path).c_str(), med);
        }
        dz = (files.back().dist - files.front().dist) / (double)(files.size() - 1);
    } else {
        double th;
        dz = numbers(sc.GetValue(files[0].path.c_str(), T_THICK), &th, 1) && th > 0 ? th
                                                                                   : 1.0;
    }
    const size_t max_bytes = opts->max_bytes ? opts->max_bytes : sc_default_max_bytes();
    sc_volume *vol = NULL;
    int rc = read_slices(ctx, files, (int)rows, (int)cols, max_bytes, &vol);
    if (rc)
        return rc;
    /* LPS: voxel (i, j, k) at IPP₀ + i·Δc·row + j·Δr·col + k·(IPPₙ − IPP₀)/(n−1);
     * RAS negates x and y */
    double step[3];
    for (int r = 0; r < 3; r++)
        step[r] = files.size() > 1
                      ? (files.back().ipp[r] - files.front().ipp[r]) / (double)(files.size() - 1)
                      : dz * n[r];
    const double sign[3] = {-1.0, -1.0, 1.0};
    for (int r = 0; r < 3; r++) {
        /* + 0.0: no negative zeros */
        vol->to_patient[4 * r + 0] = sign[r] * iop[r] * ps[1] + 0.0;
        vol->to_patient[4 * r + 1] = sign[r] * iop[3 + r] * ps[0] + 0.0;
        vol->to_patient[4 * r + 2] = sign[r] * step[r] + 0.0;
        vol->to_patient[4 * r + 3] = sign[r] * files.front().ipp[r] + 0.0;
    }
    vol->has_patient = 1;
    snprintf(vol->patient_from, sizeof vol->patient_from, "dicom");
    vol->spacing[0] = ps[1];
    vol->spacing[1] = ps[0];
    vol->spacing[2] = std::sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]);
    letters(vol->to_patient, vol->orientation);
    rc = sc_volume_finish(ctx, vol, path, "dicom");
    if (rc) {
        sc_volume_destroy(&vol);
        return rc;
    }
    *out = vol;
    return SC_OK;
}

}   // namespace

extern "C" int sc_load_dicom(sc_context *ctx, const char *path,
                             const sc_load_options *opts, sc_volume **out)
{
    static const sc_load_options none = {};
    *out = NULL;
    gdcm::Trace::SetWarningStream(gdcm_log);
    gdcm::Trace::SetErrorStream(gdcm_log);
    gdcm::Trace::SetDebugStream(gdcm_log);
    gdcm::Trace::SetDebug(false);
    gdcm::Trace::SetWarning(true);
    gdcm::Trace::SetError(true);
    try {
        return load(ctx, path, opts ? opts : &none, out);
    } catch (const std::bad_alloc &) {
        return sc_error(ctx, SC_ENOMEM, "%s: out of memory reading DICOM", path);
    } catch (const std::exception &e) {
        return sc_error(ctx, SC_EFORMAT, "%s: GDCM failed: %s", path, e.what());
    } catch (...) {
        return sc_error(ctx, SC_EFORMAT, "%s: GDCM failed on this DICOM data", path);
    }
}
