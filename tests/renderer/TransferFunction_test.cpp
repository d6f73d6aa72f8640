#include "TestSupport.h"
#include "eigenpack/player/Error.h"
#include "eigenpack/renderer/TransferFunction.h"

#include <cmath>
#include <gtest/gtest.h>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

using namespace eigenpack;

using eigenpack::test::expectErrorContaining;

namespace {} // namespace

TEST(TransferFunction, EvaluateIsPiecewiseLinearAndClampedAtTheEnds_Exact1e6) {
    TransferFunction tf({{0.2f, 0.0f, 0.0f, 0.0f, 0.0f}, {0.6f, 1.0f, 0.5f, 0.25f, 0.8f}});
    TfPoint below = tf.evaluate(0.0f), above = tf.evaluate(1.0f), mid = tf.evaluate(0.4f),
            q = tf.evaluate(0.5f);
    EXPECT_FLOAT_EQ(below.a, 0.0f);
    EXPECT_FLOAT_EQ(below.r, 0.0f);
    EXPECT_FLOAT_EQ(above.r, 1.0f);
    EXPECT_FLOAT_EQ(above.a, 0.8f);
    EXPECT_NEAR(mid.r, 0.5f, 1e-6f);
    EXPECT_NEAR(mid.g, 0.25f, 1e-6f);
    EXPECT_NEAR(mid.b, 0.125f, 1e-6f);
    EXPECT_NEAR(mid.a, 0.4f, 1e-6f);
    EXPECT_NEAR(q.a, 0.6f, 1e-6f);
    // Piecewise linear: the midpoint of any two points inside one segment evaluates to their mean.
    for (float v = 0.21f; v < 0.55f; v += 0.05f) {
        float m = tf.evaluate(v + 0.025f).a;
        EXPECT_NEAR(m, 0.5f * (tf.evaluate(v).a + tf.evaluate(v + 0.05f).a), 1e-6f);
    }
}

TEST(TransferFunction, ConstructorSortsPointsAndEqualValuesMakeAStep) {
    TransferFunction tf(
        {{1.0f, 1, 1, 1, 1.0f}, {0.5f, 0, 0, 0, 0.0f}, {0.5f, 1, 1, 1, 1.0f}, {0.0f, 0, 0, 0, 0.0f}});
    ASSERT_EQ(tf.points().size(), 4u);
    for (size_t i = 1; i < tf.points().size(); ++i)
        EXPECT_LE(tf.points()[i - 1].value, tf.points()[i].value);
    EXPECT_NEAR(tf.evaluate(0.25f).a, 0.0f, 1e-6f);
    EXPECT_NEAR(tf.evaluate(0.4999f).a, 0.0f, 1e-6f);
    EXPECT_NEAR(tf.evaluate(0.5001f).a, 1.0f, 1e-6f);
    EXPECT_NEAR(tf.evaluate(0.75f).a, 1.0f, 1e-6f);
}

TEST(TransferFunction, DefaultIsTheRampPreset) {
    TransferFunction def;
    TransferFunction ramp = TransferFunction::preset(TfPreset::Ramp);
    EXPECT_EQ(def.toJson(), ramp.toJson());
    EXPECT_LT(def.evaluate(0.1f).a, def.evaluate(0.9f).a);
}

TEST(TransferFunction, InvalidPointsThrowNamingTheProblem) {
    expectErrorContaining([] { TransferFunction tf(std::vector<TfPoint>{}); }, {"no points"});
    expectErrorContaining([] { TransferFunction tf({{1.5f, 0, 0, 0, 0}}); }, {"value", "[0, 1]"});
    expectErrorContaining([] { TransferFunction tf({{0.5f, 0, 2.0f, 0, 0}}); }, {"colour"});
    expectErrorContaining([] { TransferFunction tf({{0.5f, 0, 0, 0, -0.1f}}); }, {"opacity"});
    float nan = std::numeric_limits<float>::quiet_NaN();
    expectErrorContaining([nan] { TransferFunction tf({{nan, 0, 0, 0, 0}}); }, {"value"});
    expectErrorContaining([] { TransferFunction tf({{0.5f, 0, 0, 0, 0}}, 0.0f); }, {"referenceStep"});
}

TEST(TransferFunction, JsonRoundTripIsExactForEveryPreset) {
    for (TfPreset p : {TfPreset::CtSkin, TfPreset::CtBone, TfPreset::Mri, TfPreset::Ramp}) {
        TransferFunction tf = TransferFunction::preset(p);
        tf.referenceStep = 0.0123f;
        nlohmann::json j = tf.toJson();
        // Through text as well, as a project file would store it.
        TransferFunction back = TransferFunction::fromJson(nlohmann::json::parse(j.dump()));
        ASSERT_EQ(back.points().size(), tf.points().size()) << toString(p);
        EXPECT_EQ(back.referenceStep, tf.referenceStep);
        for (size_t i = 0; i < tf.points().size(); ++i) {
            const TfPoint &a = tf.points()[i], &b = back.points()[i];
            EXPECT_EQ(a.value, b.value);
            EXPECT_EQ(a.r, b.r);
            EXPECT_EQ(a.g, b.g);
            EXPECT_EQ(a.b, b.b);
            EXPECT_EQ(a.a, b.a);
        }
    }
}

TEST(TransferFunction, FromJsonAcceptsAPresetName) {
    TransferFunction tf = TransferFunction::fromJson(nlohmann::json{{"preset", "ct-bone"}});
    EXPECT_EQ(tf.toJson(), TransferFunction::preset(TfPreset::CtBone).toJson());
}

TEST(TransferFunction, MalformedJsonThrowsNamingTheProblem) {
    using nlohmann::json;
    expectErrorContaining([] { TransferFunction::fromJson(json::array()); }, {"expected an object"});
    expectErrorContaining([] { TransferFunction::fromJson(json::object()); }, {"points"});
    expectErrorContaining(
        [] {
            TransferFunction::fromJson(json{{"points", json::array({1})}});
        },
        {"point 0", "object"});
    expectErrorContaining(
        [] {
            TransferFunction::fromJson(json{{"points", json::array({json{{"value", 0.5}}})}});
        },
        {"point 0", "alpha"});
    expectErrorContaining(
        [] {
            TransferFunction::fromJson(json::parse(R"({"points":[{"value":0.5,"rgb":[1,1],"alpha":0.1}]})"));
        },
        {"rgb", "3"});
    expectErrorContaining(
        [] {
            TransferFunction::fromJson(
                json::parse(R"({"points":[{"value":"x","rgb":[1,1,1],"alpha":0.1}]})"));
        },
        {"value", "number"});
    expectErrorContaining(
        [] {
            TransferFunction::fromJson(json::parse(R"({"points":[{"value":0.5,"rgb":[1,1,1],"alpha":7}]})"));
        },
        {"opacity"});
    expectErrorContaining(
        [] { TransferFunction::fromJson(json::parse(R"({"referenceStep":"a","points":[]})")); },
        {"referenceStep"});
    expectErrorContaining(
        [] {
            TransferFunction::fromJson(json{{"preset", "nope"}});
        },
        {"unknown preset", "nope"});
}

TEST(TransferFunction, PresetNamesRoundTrip) {
    for (TfPreset p : {TfPreset::CtSkin, TfPreset::CtBone, TfPreset::Mri, TfPreset::Ramp}) {
        auto back = tfPresetFromName(toString(p));
        ASSERT_TRUE(back.has_value()) << toString(p);
        EXPECT_EQ(*back, p);
    }
    EXPECT_EQ(tfPresetFromName("CtSkin"), TfPreset::CtSkin);
    EXPECT_EQ(tfPresetFromName("CT_BONE"), TfPreset::CtBone);
    EXPECT_FALSE(tfPresetFromName("bogus").has_value());
}

TEST(TransferFunction, CtPresetsSeparateAirSkinAndBoneOfHeadsq) {
    // headsq_ct: uint16 0..3926 normalised over the source range.
    auto norm = [](float raw) { return raw / 3926.0f; };
    TransferFunction skin = TransferFunction::preset(TfPreset::CtSkin);
    TransferFunction bone = TransferFunction::preset(TfPreset::CtBone);
    EXPECT_EQ(skin.evaluate(norm(200)).a, 0.0f);  // air / noise
    EXPECT_GT(skin.evaluate(norm(800)).a, 0.05f); // skin
    EXPECT_GT(skin.evaluate(norm(2000)).a, skin.evaluate(norm(800)).a);
    EXPECT_EQ(bone.evaluate(norm(800)).a, 0.0f); // bone preset hides skin
    EXPECT_GT(bone.evaluate(norm(2000)).a, 0.3f);
}
