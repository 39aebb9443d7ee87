/* Tests of the JSON reader (adapters/json/json.c, json_number.c): the project's own conformance
 * cases (tests/fixtures/json), JSONTestSuite's when it is beside the repository, tokens, errors with line and column, depth, strings, and number conversion. */
#include <dirent.h>
#include <locale.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "drape/drape_json.h"
#include "support.h"

/* The project's own cases: y_ must be accepted, n_ rejected, i_ survived (either answer). */
#define OWN_DIR "tests/fixtures/json"
/* JSONTestSuite (github.com/nst/JSONTestSuite), used when a checkout sits beside the repository
 * (CI has one); DRAPE_JSON_SUITE names another folder. Without it the test says so and skips. */
#define SUITE_DIR "../shared/conformance/jsontestsuite/test_parsing"

/* strtod is replaced in this program so that a test can tell whether the reader calls it;
 * the reference conversions below use sscanf, which glibc does not route through strtod. */
static int strtod_calls = 0;

double strtod(const char* s, char** end);
double strtod(const char* s, char** end) {
    strtod_calls++;
    if (end != NULL) {
        *end = (char*)s;
    }
    return 0.0;
}

static double reference_double(const char* s) {
    double value = 0.0;
    assert_int_equal(sscanf(s, "%lf", &value), 1);
    return value;
}

static char* read_file(const char* path, size_t* length) {
    char* data = test_read_file(path, length, 0);
    if (data == NULL) {
        fail_msg("cannot read %s", path);
    }
    return data;
}

/* Tokenises text fully (size query, then into an exact token array) and walks every token. */
static drape_json_result parse_all(const char* text, size_t length, int32_t depth) {
    size_t count = 0;
    size_t count2 = 0;
    drape_json_error error;
    drape_json_result first = drape_json_parse(text, length, depth, NULL, 0, &count, &error);
    drape_json_token* tokens = (drape_json_token*)malloc((count > 0 ? count : 1) * sizeof *tokens);
    drape_json_result second;
    size_t i;
    assert_non_null(tokens);
    second = drape_json_parse(text, length, depth, tokens, count, &count2, &error);
    assert_int_equal(first, second);
    assert_int_equal(count, count2);
    if (second == DRAPE_JSON_OK) {
        for (i = 0; i < count; i++) {
            assert_true(tokens[i].next > (int32_t)i && tokens[i].next <= (int32_t)count);
            assert_true(tokens[i].parent < (int32_t)i);
            assert_true((size_t)tokens[i].offset + tokens[i].length <= length);
            if (tokens[i].type == DRAPE_JSON_STRING) {
                size_t decoded = 0;
                char buffer[64];
                drape_json_string_decode(text, &tokens[i], buffer, sizeof buffer, &decoded);
            } else if (tokens[i].type == DRAPE_JSON_NUMBER) {
                double value;
                drape_json_result r = drape_json_number(text, &tokens[i], &value);
                assert_true(r == DRAPE_JSON_OK || r == DRAPE_JSON_ERROR_RANGE);
            }
        }
    } else {
        assert_true(error.line >= 1 && error.column >= 1 && error.offset <= length);
        assert_non_null(error.message);
    }
    free(tokens);
    return second;
}

typedef struct conformance_counts {
    int accepted;
    int rejected;
    int survived;
} conformance_counts;

/* Runs every y_, n_ and i_ file of folder; fails on the first y_ rejected or n_ accepted. */
static conformance_counts run_conformance_folder(DIR* dir, const char* folder) {
    conformance_counts counts = {0, 0, 0};
    struct dirent* entry;
    while ((entry = readdir(dir)) != NULL) {
        char path[1024];
        const char* name = entry->d_name;
        size_t length;
        char* text;
        drape_json_result r;
        size_t n = strlen(name);
        if (n < 6 || strcmp(name + n - 5, ".json") != 0 || name[1] != '_') {
            continue;
        }
        snprintf(path, sizeof path, "%s/%s", folder, name);
        text = read_file(path, &length);
        r = parse_all(text, length, 0);
        free(text);
        if (name[0] == 'y') {
            if (r != DRAPE_JSON_OK) {
                fail_msg("%s: rejected valid JSON (%s)", path, drape_json_result_string(r));
            }
            counts.accepted++;
        } else if (name[0] == 'n') {
            if (r == DRAPE_JSON_OK) {
                fail_msg("%s: accepted invalid JSON", path);
            }
            counts.rejected++;
        } else if (name[0] == 'i') {
            counts.survived++;
        }
    }
    return counts;
}

static void test_own_conformance_cases(void** state) {
    DIR* dir = opendir(OWN_DIR);
    conformance_counts counts;
    (void)state;
    if (dir == NULL) {
        fail_msg("cannot open %s (run from the repository root)", OWN_DIR);
    }
    counts = run_conformance_folder(dir, OWN_DIR);
    closedir(dir);
    print_message("own cases: %d y_ accepted, %d n_ rejected, %d i_ survived\n", counts.accepted, counts.rejected,
                  counts.survived);
    /* As many as the folder holds today, so that a lost file is noticed. */
    assert_true(counts.accepted >= 20);
    assert_true(counts.rejected >= 40);
    assert_true(counts.survived >= 5);
}

static void test_conformance_suite(void** state) {
    const char* folder = getenv("DRAPE_JSON_SUITE") != NULL ? getenv("DRAPE_JSON_SUITE") : SUITE_DIR;
    DIR* dir = opendir(folder);
    conformance_counts counts;
    (void)state;
    if (dir == NULL) {
        print_message("conformance: skipped, JSONTestSuite not found at %s (it is not part of the repository; "
                      "the project's own cases in " OWN_DIR " ran; set DRAPE_JSON_SUITE to a test_parsing folder "
                      "to run it)\n",
                      folder);
        skip();
    }
    counts = run_conformance_folder(dir, folder);
    closedir(dir);
    print_message("conformance: %d y_ accepted, %d n_ rejected, %d i_ survived\n", counts.accepted, counts.rejected,
                  counts.survived);
    assert_true(counts.accepted >= 90);
    assert_true(counts.rejected >= 180);
    assert_true(counts.survived >= 30);
}

static void test_tokens_describe_the_tree(void** state) {
    static const char text[] = "{\"a\": [1, 2, {\"b\": null}],\n \"c\": \"x\"}";
    drape_json_token t[16];
    size_t count = 0;
    (void)state;
    assert_int_equal(drape_json_parse(text, strlen(text), 0, t, 16, &count, NULL), DRAPE_JSON_OK);
    assert_int_equal(count, 10);
    assert_int_equal(t[0].type, DRAPE_JSON_OBJECT);
    assert_int_equal(t[0].count, 2);
    assert_int_equal(t[0].next, 10);
    assert_true(drape_json_string_equals(text, &t[1], "a"));
    assert_int_equal(t[2].type, DRAPE_JSON_ARRAY);
    assert_int_equal(t[2].count, 3);
    assert_int_equal(t[2].parent, 0);
    assert_int_equal(t[2].next, 8);
    assert_int_equal(t[5].type, DRAPE_JSON_OBJECT);
    assert_int_equal(t[5].parent, 2);
    assert_int_equal(t[7].type, DRAPE_JSON_NULL);
    assert_true(drape_json_string_equals(text, &t[8], "c"));
    assert_int_equal(t[8].line, 2);
    assert_int_equal(t[8].column, 2);
    assert_int_equal(t[9].type, DRAPE_JSON_STRING);
    assert_int_equal(t[9].length, 1);
}

static void test_errors_name_line_and_column(void** state) {
    static const struct {
        const char* text;
        drape_json_result result;
        int32_t line;
        int32_t column;
    } cases[] = {
        {"{\n  \"a\": 1,\n  \"b\": ]\n}", DRAPE_JSON_ERROR_SYNTAX, 3, 8},
        {"[1, 2", DRAPE_JSON_ERROR_SYNTAX, 1, 6},
        {"[\"\xc3\xa9\xc3\xa9\", x]", DRAPE_JSON_ERROR_SYNTAX, 1, 8}, /* columns count code points */
        {"[\"\xff\"]", DRAPE_JSON_ERROR_ENCODING, 1, 3},
        {"[\"\xc0\xaf\"]", DRAPE_JSON_ERROR_ENCODING, 1, 3},          /* overlong */
        {"[\"\xed\xa0\x80\"]", DRAPE_JSON_ERROR_ENCODING, 1, 3},      /* an encoded surrogate */
        {"[\"\\ud800\"]", DRAPE_JSON_ERROR_ENCODING, 1, 3},            /* a lone high surrogate */
        {"[\"\\udc00\\ud800\"]", DRAPE_JSON_ERROR_ENCODING, 1, 3},     /* inverted pair */
        {"[NaN]", DRAPE_JSON_ERROR_SYNTAX, 1, 2},
        {"[-Infinity]", DRAPE_JSON_ERROR_SYNTAX, 1, 3},
        {"[01]", DRAPE_JSON_ERROR_SYNTAX, 1, 3},
        {"[1.]", DRAPE_JSON_ERROR_SYNTAX, 1, 4},
        {"{\"a\" 1}", DRAPE_JSON_ERROR_SYNTAX, 1, 6},
        {"[1] [2]", DRAPE_JSON_ERROR_SYNTAX, 1, 5},
        {"", DRAPE_JSON_ERROR_SYNTAX, 1, 1},
        {"  \n ", DRAPE_JSON_ERROR_SYNTAX, 2, 2},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        drape_json_error error;
        size_t count;
        drape_json_result r = drape_json_parse(cases[i].text, strlen(cases[i].text), 0, NULL, 0, &count, &error);
        if (r != cases[i].result || error.line != cases[i].line || error.column != cases[i].column) {
            fail_msg("case %d: %s at %d:%d (%s), expected %s at %d:%d", (int)i, drape_json_result_string(r),
                     error.line, error.column, error.message, drape_json_result_string(cases[i].result),
                     cases[i].line, cases[i].column);
        }
    }
}

static void test_depth_is_limited_without_recursion(void** state) {
    enum { DEEP = 100000 };
    char* text = (char*)malloc(2 * DEEP);
    drape_json_error error;
    size_t count;
    int i;
    (void)state;
    assert_non_null(text);
    for (i = 0; i < DEEP; i++) {
        text[i] = '[';
        text[2 * DEEP - 1 - i] = ']';
    }
    assert_int_equal(drape_json_parse(text, 2 * DEEP, 0, NULL, 0, &count, &error), DRAPE_JSON_ERROR_DEPTH);
    assert_int_equal(error.column, DRAPE_JSON_DEFAULT_DEPTH + 1);
    /* Exactly at the limit is fine, one more is not. */
    assert_int_equal(drape_json_parse(text + DEEP - 32, 64, 32, NULL, 0, &count, NULL), DRAPE_JSON_OK);
    assert_int_equal(count, 32);
    assert_int_equal(drape_json_parse(text + DEEP - 33, 66, 32, NULL, 0, &count, NULL), DRAPE_JSON_ERROR_DEPTH);
    free(text);
}

static void test_short_token_array_reports_the_count_needed(void** state) {
    static const char text[] = "[1, [2, 3], {\"k\": true}]";
    drape_json_token t[3];
    size_t count = 0;
    (void)state;
    assert_int_equal(drape_json_parse(text, strlen(text), 0, t, 3, &count, NULL), DRAPE_JSON_ERROR_TOO_MANY_TOKENS);
    assert_int_equal(count, 8);
    assert_int_equal(drape_json_parse(text, strlen(text), 0, NULL, 0, &count, NULL), DRAPE_JSON_OK);
    assert_int_equal(count, 8);
}

static void test_strings_decode_escapes_exactly(void** state) {
    static const char text[] = "[\"a\\\"b\\\\c\\/d\\b\\f\\n\\r\\t\", \"\\u00e9\\u20ac\", \"\\ud834\\udd1e\", \"x\\u0000y\"]";
    drape_json_token t[8];
    size_t count = 0;
    size_t length = 0;
    char out[32];
    (void)state;
    assert_int_equal(drape_json_parse(text, strlen(text), 0, t, 8, &count, NULL), DRAPE_JSON_OK);
    assert_int_equal(drape_json_string_decode(text, &t[1], out, sizeof out, &length), DRAPE_JSON_OK);
    assert_int_equal(length, 12);
    assert_memory_equal(out, "a\"b\\c/d\b\f\n\r\t", 13);
    assert_int_equal(drape_json_string_decode(text, &t[2], out, sizeof out, &length), DRAPE_JSON_OK);
    assert_string_equal(out, "\xc3\xa9\xe2\x82\xac");
    assert_int_equal(drape_json_string_decode(text, &t[3], out, sizeof out, &length), DRAPE_JSON_OK);
    assert_string_equal(out, "\xf0\x9d\x84\x9e");
    assert_int_equal(drape_json_string_decode(text, &t[4], out, sizeof out, &length), DRAPE_JSON_OK);
    assert_int_equal(length, 3);
    assert_memory_equal(out, "x\0y", 4);
    assert_true(drape_json_string_equals(text, &t[2], "\xc3\xa9\xe2\x82\xac"));
    assert_false(drape_json_string_equals(text, &t[2], "\xc3\xa9"));
    assert_false(drape_json_string_equals(text, &t[4], "x"));
    /* Too small: the size query still tells the length. */
    assert_int_equal(drape_json_string_decode(text, &t[1], out, 12, &length), DRAPE_JSON_ERROR_BUFFER_TOO_SMALL);
    assert_int_equal(length, 12);
    assert_int_equal(drape_json_string_decode(text, &t[1], NULL, 0, &length), DRAPE_JSON_ERROR_BUFFER_TOO_SMALL);
    assert_int_equal(length, 12);
}

static void expect_number(const char* text, double expected) {
    double value = -12345.0;
    drape_json_result r = drape_json_decimal_to_double(text, strlen(text), &value);
    if (r != DRAPE_JSON_OK || memcmp(&value, &expected, sizeof value) != 0) {
        fail_msg("%s: got %.17g (%s), expected %.17g", text, value, drape_json_result_string(r), expected);
    }
}

static void test_numbers_round_correctly_in_hard_cases(void** state) {
    static const char* const hard[] = {
        "2.2250738585072011e-308", "2.2250738585072012e-308", "4.9e-324", "2.4703282292062327e-324",
        "2.4703282292062328e-324", "1.7976931348623157e308", "1.7976931348623158e308", "9007199254740993",
        "9007199254740993.000000000000000000000000000001", "0.1", "1e23", "8.98846567431158e307",
        "123456789012345678901234567890", "0.000000000000000000000000000000000001234",
        "3.141592653589793238462643383279502884197169399375105820974944592307816406286",
        "7.2057594037927933e16", "1.00000000000000011102230246251565404236316680908203125",
        "1.00000000000000011102230246251565404236316680908203124", "5e-324", "1e-323", "-0.5", "-1e-7"};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof hard / sizeof hard[0]; i++) {
        expect_number(hard[i], reference_double(hard[i]));
    }
    expect_number("-0", -0.0);
    expect_number("0e999999999", 0.0);
    expect_number("1e-400", 0.0);
}

static void test_numbers_match_the_c_library_on_random_inputs(void** state) {
    uint64_t seed = 0x9e3779b97f4a7c15u;
    char text[1200];
    int i;
    (void)state;
    for (i = 0; i < 200000; i++) {
        int p = 0;
        int digits;
        int point;
        int d;
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        if (seed & 1) {
            text[p++] = '-';
        }
        digits = 1 + (int)((seed >> 8) % (i % 16 == 0 ? 800u : 20u));
        point = (int)((seed >> 20) % (uint64_t)(digits + 1));
        text[p++] = (char)('1' + (seed >> 30) % 9);
        for (d = 1; d < digits; d++) {
            uint64_t r = seed * (uint64_t)(d + 1) * 0x2545f4914f6cdd1du;
            if (d == point) {
                text[p++] = '.';
            }
            /* Runs of 0 and 9 make numbers near halfway points. */
            text[p++] = (char)('0' + ((r >> 40) % 3 == 0 ? ((r >> 50) & 1) * 9 : (r >> 33) % 10));
        }
        if ((seed >> 40) & 1) {
            p += snprintf(text + p, sizeof text - (size_t)p, "e%d", (int)((seed >> 44) % 700) - 350);
        }
        text[p] = '\0';
        {
            double expected = reference_double(text);
            double value = 0.0;
            drape_json_result r = drape_json_decimal_to_double(text, (size_t)p, &value);
            if (expected - expected != 0) {
                assert_int_equal(r, DRAPE_JSON_ERROR_RANGE);
            } else if (r != DRAPE_JSON_OK || memcmp(&value, &expected, sizeof value) != 0) {
                fail_msg("%s: got %.17g, expected %.17g", text, value, expected);
            }
        }
    }
}

static void test_overflow_is_a_range_error(void** state) {
    double value = 0.0;
    (void)state;
    assert_int_equal(drape_json_decimal_to_double("1e400", 5, &value), DRAPE_JSON_ERROR_RANGE);
    assert_true(value > 1e308);
    assert_int_equal(drape_json_decimal_to_double("-1.7976931348623159e308", 23, &value), DRAPE_JSON_ERROR_RANGE);
    assert_true(value < -1e308);
    assert_int_equal(drape_json_decimal_to_double("1e", 2, &value), DRAPE_JSON_ERROR_SYNTAX);
    assert_int_equal(drape_json_decimal_to_double("0x10", 4, &value), DRAPE_JSON_ERROR_SYNTAX);
    assert_int_equal(drape_json_decimal_to_double("inf", 3, &value), DRAPE_JSON_ERROR_SYNTAX);
    assert_int_equal(drape_json_decimal_to_double(" 1", 2, &value), DRAPE_JSON_ERROR_SYNTAX);
    assert_int_equal(drape_json_decimal_to_double("1,5", 3, &value), DRAPE_JSON_ERROR_SYNTAX);
}

/* Parses a few numbers in the current locale and checks them against constants of the compiler. */
static void check_numbers_in_current_locale(void) {
    static const char text[] = "[0.5, 3.25, -2.5e10, 1e-3, 0.1, 6.02214076e23]";
    const double expected[] = {0.5, 3.25, -2.5e10, 1e-3, 0.1, 6.02214076e23};
    drape_json_token t[8];
    size_t count = 0;
    int i;
    assert_int_equal(drape_json_parse(text, strlen(text), 0, t, 8, &count, NULL), DRAPE_JSON_OK);
    for (i = 0; i < 6; i++) {
        double value = 0.0;
        assert_int_equal(drape_json_number(text, &t[i + 1], &value), DRAPE_JSON_OK);
        assert_memory_equal(&value, &expected[i], sizeof value);
    }
}

static void test_numbers_do_not_depend_on_the_locale(void** state) {
    static const char* const comma_locales[] = {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8",
                                                "pt_BR.UTF-8", "pt_BR.utf8", "de_DE", "fr_FR"};
    size_t i;
    const char* used = NULL;
    (void)state;
    for (i = 0; i < sizeof comma_locales / sizeof comma_locales[0] && used == NULL; i++) {
        if (setlocale(LC_ALL, comma_locales[i]) != NULL && strcmp(localeconv()->decimal_point, ",") == 0) {
            used = comma_locales[i];
        }
    }
    if (used != NULL) {
        print_message("numbers checked under the decimal-comma locale %s\n", used);
        check_numbers_in_current_locale();
    } else {
        print_message("no decimal-comma locale is installed; numbers checked under \"C\" only, and the reader "
                      "is shown not to call strtod\n");
    }
    setlocale(LC_ALL, "C");
    check_numbers_in_current_locale();
    /* strtod is this program's counting stub: a reader that used it would have parsed zeros. */
    strtod_calls = 0;
    check_numbers_in_current_locale();
    assert_int_equal(strtod_calls, 0);
    assert_true(strtod("1.5", NULL) == 0.0 && strtod_calls == 1);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_own_conformance_cases),
        cmocka_unit_test(test_conformance_suite),
        cmocka_unit_test(test_tokens_describe_the_tree),
        cmocka_unit_test(test_errors_name_line_and_column),
        cmocka_unit_test(test_depth_is_limited_without_recursion),
        cmocka_unit_test(test_short_token_array_reports_the_count_needed),
        cmocka_unit_test(test_strings_decode_escapes_exactly),
        cmocka_unit_test(test_numbers_round_correctly_in_hard_cases),
        cmocka_unit_test(test_numbers_match_the_c_library_on_random_inputs),
        cmocka_unit_test(test_overflow_is_a_range_error),
        cmocka_unit_test(test_numbers_do_not_depend_on_the_locale),
    };
    return cmocka_run_group_tests_name("json", tests, NULL, NULL);
}
