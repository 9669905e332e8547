// Calls an application's callback with C++ exceptions caught, as Embree's
// API functions catch them (RTC_CATCH_END): Rust can not catch a foreign
// exception, and one unwinding into the shim's Rust frames would abort
// the process, where Embree reports an error and returns.

#include <cstddef>
#include <cstring>
#include <cxxabi.h>
#include <exception>
#include <new>

extern "C" {

// Calls f(data); the outcome: 0 returned, 1 std::bad_alloc, 2 another
// std::exception (its what() copied into `what`), 3 anything else.
int rsa_embree3_call_guarded(void (*f)(void *), void *data, char *what, std::size_t n) {
    try {
        f(data);
        return 0;
    } catch (abi::__forced_unwind &) {
        // Thread cancellation must go on unwinding.
        throw;
    } catch (std::bad_alloc &) {
        return 1;
    } catch (std::exception &e) {
        if (n > 0) {
            std::strncpy(what, e.what(), n - 1);
            what[n - 1] = '\0';
        }
        return 2;
    } catch (...) {
        return 3;
    }
}
}
