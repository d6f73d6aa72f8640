#include "eigenpack/core/ViewSet.h"
#include "eigenpack/player/Error.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace eigenpack;

TEST(ViewSet, ThesisDefaultIs900ViewsOn3_6And20DegreeSteps) {
    ViewSet vs{ViewSetSettings{}};
    ASSERT_EQ(vs.size(), 900);
    EXPECT_FLOAT_EQ(vs[1].azimuthDeg - vs[0].azimuthDeg, 3.6f);
    EXPECT_FLOAT_EQ(vs[0].elevationDeg, -80.0f);
    EXPECT_FLOAT_EQ(vs[899].elevationDeg, 80.0f);
    EXPECT_FLOAT_EQ(vs[100].elevationDeg - vs[0].elevationDeg, 20.0f);
    for (const auto& v : vs.views()) {
        // Every camera looks at the origin from its own (azimuth, elevation).
        Vec3 d = normalize(v.camera.eye);
        float el = std::asin(d.y) * 180.0f / kPi;
        EXPECT_NEAR(el, v.elevationDeg, 1e-3f);
    }
}

TEST(ViewSet, HemisphereStaysAboveTheEquator) {
    ViewSetSettings s;
    s.azimuthCount = 12;
    s.elevationCount = 4;
    s.hemisphere = true;
    ViewSet vs{s};
    ASSERT_EQ(vs.size(), 48);
    for (const auto& v : vs.views())
        EXPECT_GE(v.elevationDeg, 0.0f);
}

TEST(ViewSet, SurroundingViewsOfAStoredViewIsThatView) {
    ViewSet vs{ViewSetSettings{}};
    for (int i : {0, 57, 450, 899}) {
        SurroundingViews s = vs.surrounding(vs[i].azimuthDeg, vs[i].elevationDeg);
        float wSelf = 0;
        for (int k = 0; k < s.count; ++k)
            if (s.index[size_t(k)] == i) wSelf = s.weight[size_t(k)];
        EXPECT_NEAR(wSelf, 1.0f, 1e-4f) << i;
    }
}

TEST(ViewSet, SurroundingWeightsSumToOneAndBracketTheDirection) {
    ViewSet vs{ViewSetSettings{}};
    for (float az : {0.0f, 1.8f, 359.0f, 181.3f})
        for (float el : {-90.0f, -75.0f, 0.0f, 10.0f, 85.0f}) {
            SurroundingViews s = vs.surrounding(az, el);
            ASSERT_GE(s.count, 1);
            float sum = 0;
            for (int k = 0; k < s.count; ++k) {
                sum += s.weight[size_t(k)];
                const View& v = vs[s.index[size_t(k)]];
                float daz = std::fabs(std::remainder(v.azimuthDeg - az, 360.0f));
                EXPECT_LE(daz, 3.6f + 1e-3f);
            }
            EXPECT_NEAR(sum, 1.0f, 1e-5f);
        }
}

TEST(ViewSet, ScatteredViewsRoundTripThroughJson) {
    ViewSet vs(ViewSetSettings{}, {{0, 0}, {90, 10}, {180, -30}});
    ViewSet back = ViewSet::fromJson(vs.toJson());
    ASSERT_EQ(back.size(), 3);
    EXPECT_FALSE(back.isGrid());
    EXPECT_FLOAT_EQ(back[1].azimuthDeg, 90.0f);
    EXPECT_EQ(back.surrounding(90, 10).index[0], 1);
}

TEST(ViewSet, ImpossibleSettingsAreRejected) {
    ViewSetSettings s;
    s.azimuthCount = 0;
    EXPECT_THROW(ViewSet{s}, Error);
    EXPECT_THROW(viewSetSettingsFromJson(nlohmann::json{{"projection", "fisheye"}}), Error);
    EXPECT_THROW(viewSetSettingsFromJson(nlohmann::json{{"azimuth_count", "many"}}), Error);
}

// Regression (fuzz_imageset_manifest): a non-boolean "grid" threw nlohmann's type_error out of
// fromJson, past loadImageSet's catch of Error (std::terminate in the fuzzer, "error: [json...]"
// without the file in the CLI). Wrong types anywhere in a view set are eigenpack::Error.
TEST(ViewSet, WrongTypesInJsonAreErrors) {
    const nlohmann::json good = ViewSet(ViewSetSettings{}).toJson();
    for (auto [key, value] : {std::pair<const char*, nlohmann::json>{"grid", "type"},
                              {"grid", 1},
                              {"hemisphere", "no"},
                              {"projection", 3},
                              {"azimuth_count", 4.5},
                              {"fov_y_deg", "wide"},
                              {"max_elevation_deg", 1e300}}) {
        nlohmann::json j = good;
        j[key] = value;
        EXPECT_THROW(ViewSet::fromJson(j), Error) << key << " = " << value.dump();
    }
    nlohmann::json list = good;
    list["grid"] = false;
    list["views"] = nlohmann::json::array({nlohmann::json::array({"a", 0})});
    EXPECT_THROW(ViewSet::fromJson(list), Error);
}
