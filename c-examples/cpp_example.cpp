// cpp_example.cpp: librsa from C++17, the way a C++ renderer would wrap
// it: handles owned by std::unique_ptr with the library's _free
// functions, errors turned into exceptions carrying rsa_last_error(),
// queries returning std::optional, and two std::threads shooting the
// same accelerator at once (API.md: a built rsa_accel is thread-safe).
//
//     cpp_example [ACCEL]      exit 0 when every answer is the known one

#include <rsa.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace {

struct SceneFree {
    void operator()(rsa_scene *s) const noexcept { rsa_scene_free(s); }
};
struct AccelFree {
    void operator()(rsa_accel *a) const noexcept { rsa_free(a); }
};
using Scene = std::unique_ptr<rsa_scene, SceneFree>;
using Accel = std::unique_ptr<rsa_accel, AccelFree>;

struct Error : std::runtime_error {
    rsa_status status;
    Error(rsa_status st, const std::string &what) : std::runtime_error(what), status(st) {}
};

void check(rsa_status st)
{
    if (st != RSA_OK)
        throw Error(st, rsa_last_error());
}

Accel build(const Scene &scene, const char *name)
{
    rsa_accel *a = nullptr;
    check(rsa_build(scene.get(), name, &a));
    return Accel(a);
}

std::optional<rsa_hit> shoot(rsa_accel *a, const rsa_ray &r)
{
    rsa_hit h{};
    if (rsa_shoot(a, &r, &h))
        return h;
    return std::nullopt;
}

rsa_ray ray_from(std::array<float, 3> o, std::array<float, 3> d)
{
    return rsa_ray{{o[0], o[1], o[2]}, 0.0f, {d[0], d[1], d[2]}, INFINITY};
}

} // namespace

int main(int argc, char **argv)
{
    try {
        // A row of 16 spheres along x (ids 0..15), and behind them a wall of
        // two triangles (ids 16, 17) at y = 5.
        Scene scene(rsa_scene_new());
        std::vector<float> spheres;
        for (int i = 0; i < 16; i++)
            spheres.insert(spheres.end(), {static_cast<float>(3 * i), 0.0f, 0.0f, 1.0f});
        uint32_t first = 0;
        check(rsa_scene_add_spheres(scene.get(), spheres.data(), 16, &first));
        const std::array<float, 12> wall = {-5, 5, -5, 50, 5, -5, 50, 5, 5, -5, 5, 5};
        const std::array<uint32_t, 6> tris = {0, 1, 2, 0, 2, 3};
        check(rsa_scene_add_triangles(scene.get(), wall.data(), 4, tris.data(), 2, &first));
        if (first != 16 || rsa_scene_size(scene.get()) != 18)
            throw std::logic_error("unexpected ids");

        Accel accel = build(scene, argc > 1 ? argv[1] : nullptr);
        scene.reset(); // the accel keeps what it needs

        // Two threads, each shooting at every sphere centre from -y and
        // between the spheres onto the wall.
        std::array<int, 2> wrong{};
        auto work = [&](int t) {
            for (int k = 0; k < 2000; k++) {
                const int i = (k + t) % 16;
                const float x = static_cast<float>(3 * i);
                const auto centre = shoot(accel.get(), ray_from({x, -10, 0}, {0, 1, 0}));
                if (!centre || centre->id != static_cast<uint32_t>(i) || std::fabs(centre->t - 9.0f) > 1e-4f)
                    wrong[t]++;
                const auto gap = shoot(accel.get(), ray_from({x + 1.5f, -10, 0}, {0, 1, 0}));
                if (!gap || (gap->id != 16 && gap->id != 17) || std::fabs(gap->t - 15.0f) > 1e-4f)
                    wrong[t]++;
                const rsa_ray short_of_wall{{x + 1.5f, -10, 0}, 0.0f, {0, 1, 0}, 14.0f};
                if (rsa_occluded(accel.get(), &short_of_wall))
                    wrong[t]++;
            }
        };
        std::thread other(work, 1);
        work(0);
        other.join();

        rsa_output out{};
        out.size = sizeof out;
        check(rsa_report(accel.get(), &out));
        std::printf("accel: %s\n", out.accel);
        std::printf("n_rays %llu, n_hits %llu, r_SI %.4f\n", static_cast<unsigned long long>(out.n_rays),
                    static_cast<unsigned long long>(out.n_hits), out.r_si);
        if (out.n_rays != 2 * 2000 * 3 || out.n_hits != 2 * 2000 * 2 || wrong[0] + wrong[1] != 0) {
            std::printf("cpp_example: %d wrong answers\n", wrong[0] + wrong[1]);
            return 1;
        }

        // An error arrives as an exception with the library's message.
        try {
            Scene empty(rsa_scene_new());
            build(empty, "kdtre");
            std::printf("cpp_example: 'kdtre' was accepted\n");
            return 1;
        } catch (const Error &e) {
            std::printf("expected error: %s\n", e.what());
        }
        std::printf("cpp_example: all answers right on two threads\n");
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "cpp_example: %s\n", e.what());
        return 1;
    }
}
