// plot_shim.cpp - the drawing primitives of canvas.h on OpenCV: canvas, polyline
// (solid or dashed), rectangle, text (horizontal or rotated), PNG encoding.
// No layout here: plot.c decides where everything goes.
#include "canvas.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

struct msk_canvas {
    cv::Mat img;       // CV_8UC3, BGR
    cv::Rect clip;     // polylines are drawn into img(clip)
    std::string error; // first OpenCV error, reported by msk_canvas_encode_png
};

namespace {

const int kShift = 4; // sub-pixel bits of the anti-aliased line coordinates
const double kScale = 1 << kShift;
const double kLimit = 1e6;
const double kDash = 10.0, kGap = 6.0;

cv::Scalar bgr(msk_rgb c) { return cv::Scalar(c.b, c.g, c.r); }

double clamp_coord(double v)
{
    if (!(v == v)) return 0.0; // NaN: plot.c never sends one
    return std::max(-kLimit, std::min(kLimit, v));
}

cv::Point fixed(double x, double y)
{
    return cv::Point((int)std::lround(x * kScale), (int)std::lround(y * kScale));
}

int font_face(int bold) { return bold ? cv::FONT_HERSHEY_DUPLEX : cv::FONT_HERSHEY_SIMPLEX; }

int font_thickness(double height, int bold)
{
    (void)bold;
    return height >= 24 ? 2 : 1;
}

// Hershey fonts know ASCII 32..126 only.
std::string ascii(const char *text)
{
    std::string s = text ? text : "";
    for (char &ch : s)
        if ((unsigned char)ch < 32 || (unsigned char)ch > 126) ch = '?';
    return s;
}

struct Font {
    int face, thickness;
    double scale;
};

Font font_for(double height, int bold)
{
    Font f;
    f.face = font_face(bold);
    f.thickness = font_thickness(height, bold);
    f.scale = cv::getFontScaleFromHeight(f.face, std::max(1, (int)std::lround(height)), f.thickness);
    return f;
}

// Box of s: w x (ascent + descent), and the ascent (baseline offset from the top).
void box(const std::string &s, const Font &f, int *w, int *h, int *ascent)
{
    int baseline = 0;
    cv::Size sz = cv::getTextSize(s.empty() ? std::string(" ") : s, f.face, f.scale, f.thickness, &baseline);
    *w = s.empty() ? 0 : sz.width + f.thickness;
    *ascent = sz.height + f.thickness;
    *h = *ascent + baseline;
}

void remember(msk_canvas *c, const char *what, const std::exception &e)
{
    if (c && c->error.empty()) c->error = std::string(what) + ": " + e.what();
}

} // namespace

extern "C" {

msk_canvas *msk_canvas_new(int width, int height, msk_rgb background)
{
    if (width < 1 || height < 1 || width > 32767 || height > 32767) return nullptr;
    try {
        msk_canvas *c = new msk_canvas;
        c->img = cv::Mat(height, width, CV_8UC3, bgr(background));
        c->clip = cv::Rect(0, 0, width, height);
        return c;
    } catch (...) {
        return nullptr;
    }
}

void msk_canvas_free(msk_canvas *c) { delete c; }

void msk_canvas_clip(msk_canvas *c, int x0, int y0, int x1, int y1)
{
    if (!c) return;
    cv::Rect all(0, 0, c->img.cols, c->img.rows);
    cv::Rect r = cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)) & all;
    c->clip = r.area() > 0 ? r : all;
}

void msk_canvas_polyline(msk_canvas *c, int n, const double *x, const double *y, msk_rgb colour,
                         int thickness, int dashed)
{
    if (!c || n < 1 || !x || !y) return;
    try {
        cv::Mat roi = c->img(c->clip);
        const double ox = c->clip.x, oy = c->clip.y;
        const int t = std::max(1, thickness);
        const cv::Scalar col = bgr(colour);
        std::vector<cv::Point2d> p((size_t)n);
        for (int i = 0; i < n; i++) p[(size_t)i] = {clamp_coord(x[i]) - ox, clamp_coord(y[i]) - oy};
        if (n == 1) { // a lone point: a dot of radius thickness + 1
            cv::circle(roi, fixed(p[0].x, p[0].y), (int)std::lround((t + 1) * kScale), col, cv::FILLED,
                       cv::LINE_AA, kShift);
            return;
        }
        if (!dashed) {
            std::vector<cv::Point> q((size_t)n);
            for (int i = 0; i < n; i++) q[(size_t)i] = fixed(p[(size_t)i].x, p[(size_t)i].y);
            cv::polylines(roi, q, false, col, t, cv::LINE_AA, kShift);
            return;
        }
        // Dashes follow the path: the pattern continues across vertices.
        double phase = 0.0; // distance into the current dash+gap period
        const double period = kDash + kGap;
        for (int i = 0; i + 1 < n; i++) {
            cv::Point2d a = p[(size_t)i], b = p[(size_t)i + 1];
            double len = std::hypot(b.x - a.x, b.y - a.y);
            double s = 0.0;
            while (s < len) {
                double step;
                if (phase < kDash) {
                    step = std::min(kDash - phase, len - s);
                    cv::Point2d u = a + (b - a) * (s / len), v = a + (b - a) * ((s + step) / len);
                    cv::line(roi, fixed(u.x, u.y), fixed(v.x, v.y), col, t, cv::LINE_AA, kShift);
                } else {
                    step = std::min(period - phase, len - s);
                }
                s += step;
                phase += step;
                if (phase >= period) phase -= period;
            }
        }
    } catch (const std::exception &e) {
        remember(c, "polyline", e);
    }
}

void msk_canvas_rect(msk_canvas *c, int x0, int y0, int x1, int y1, msk_rgb colour, int thickness)
{
    if (!c) return;
    try {
        if (x1 < x0) std::swap(x0, x1);
        if (y1 < y0) std::swap(y0, y1);
        if (thickness <= 0) {
            cv::Rect r = cv::Rect(x0, y0, x1 - x0, y1 - y0) & cv::Rect(0, 0, c->img.cols, c->img.rows);
            if (r.area() > 0) c->img(r).setTo(bgr(colour));
        } else if (x1 > x0 && y1 > y0) {
            cv::rectangle(c->img, cv::Point(x0, y0), cv::Point(x1 - 1, y1 - 1), bgr(colour), thickness,
                          cv::LINE_8);
        }
    } catch (const std::exception &e) {
        remember(c, "rect", e);
    }
}

void msk_canvas_text_size(const char *text, double height, int bold, int *w, int *h)
{
    int tw = 0, th = 0, ascent = 0;
    try {
        box(ascii(text), font_for(height, bold), &tw, &th, &ascent);
    } catch (...) {
        tw = th = 0;
    }
    if (w) *w = tw;
    if (h) *h = th;
}

void msk_canvas_text(msk_canvas *c, const char *text, int x, int y, double height, int bold,
                     msk_rgb colour, int vertical)
{
    if (!c) return;
    try {
        std::string s = ascii(text);
        if (s.empty()) return;
        Font f = font_for(height, bold);
        int w, h, ascent;
        box(s, f, &w, &h, &ascent);
        if (!vertical) {
            cv::putText(c->img, s, cv::Point(x, y + ascent), f.face, f.scale, bgr(colour), f.thickness,
                        cv::LINE_AA);
            return;
        }
        // OpenCV cannot rotate text: take the canvas under the (h wide, w high)
        // box, turn it clockwise, write horizontally, turn it back.
        cv::Rect target(x, y, h, w);
        cv::Rect all(0, 0, c->img.cols, c->img.rows);
        if ((target & all) != target) {
            // Partly outside: draw into a padded copy of the visible part.
            cv::Mat patch(target.size(), c->img.type(), cv::Scalar::all(255));
            cv::Rect vis = target & all;
            if (vis.area() > 0) c->img(vis).copyTo(patch(vis - target.tl()));
            cv::Mat turned;
            cv::rotate(patch, turned, cv::ROTATE_90_CLOCKWISE);
            cv::putText(turned, s, cv::Point(0, ascent), f.face, f.scale, bgr(colour), f.thickness, cv::LINE_AA);
            cv::rotate(turned, patch, cv::ROTATE_90_COUNTERCLOCKWISE);
            if (vis.area() > 0) patch(vis - target.tl()).copyTo(c->img(vis));
            return;
        }
        cv::Mat turned;
        cv::rotate(c->img(target), turned, cv::ROTATE_90_CLOCKWISE);
        cv::putText(turned, s, cv::Point(0, ascent), f.face, f.scale, bgr(colour), f.thickness, cv::LINE_AA);
        cv::Mat back;
        cv::rotate(turned, back, cv::ROTATE_90_COUNTERCLOCKWISE);
        back.copyTo(c->img(target));
    } catch (const std::exception &e) {
        remember(c, "text", e);
    }
}

int msk_canvas_encode_png(const msk_canvas *c, unsigned char **data, size_t *size, char *msg,
                          size_t msgsize)
{
    auto fail = [&](const std::string &m) {
        if (msg && msgsize) std::snprintf(msg, msgsize, "%s", m.c_str());
        return MSK_FAIL;
    };
    if (!c || !data || !size) return fail("no canvas");
    *data = nullptr;
    *size = 0;
    if (!c->error.empty()) return fail(c->error);
    try {
        std::vector<unsigned char> buf;
        if (!cv::imencode(".png", c->img, buf)) return fail("OpenCV cannot encode PNG");
        unsigned char *out = (unsigned char *)std::malloc(buf.empty() ? 1 : buf.size());
        if (!out) return fail("out of memory");
        if (!buf.empty()) std::memcpy(out, buf.data(), buf.size());
        *data = out;
        *size = buf.size();
        return MSK_OK;
    } catch (const std::exception &e) {
        return fail(std::string("PNG encoding: ") + e.what());
    }
}

long msk_plot_png_coloured_pixels(const char *path)
{
    try {
        cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
        if (m.empty()) return -1;
        long n = 0;
        for (int r = 0; r < m.rows; r++)
            for (int c = 0; c < m.cols; c++) {
                cv::Vec3b p = m.at<cv::Vec3b>(r, c);
                int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
                n += hi - lo > 64;
            }
        return n;
    } catch (const std::exception &) {
        return -1;
    }
}

} // extern "C"
